"""Run with a Python that has bpy (``pip install bpy``): import each FBX named on the command line with Blender's
importer and print ``JSON`` + {path: {mesh object: world-space vertices (rest, Blender's Z-up metres)}} on one line.
Used by tests/test_fbx_blender.py; an importer failure is reported as {"error": ...}."""
import json
import sys

import bpy


def _patch_lights():
    """bpy 5.0 without Cycles: the importer's light reader sets a Cycles property that is not there."""
    from io_scene_fbx import import_fbx

    original = import_fbx.blen_read_light
    if getattr(original, "patched", False):
        return

    def read_light(*args, **kwargs):
        try:
            return original(*args, **kwargs)
        except AttributeError:
            return bpy.data.lights.new("light", "POINT")

    read_light.patched = True
    import_fbx.blen_read_light = read_light


def dump(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _patch_lights()
    bpy.ops.import_scene.fbx(filepath=path)
    out = {}
    for ob in bpy.context.scene.objects:
        if ob.type == "MESH":
            m = ob.matrix_world
            out.setdefault(ob.name, []).extend([list(m @ v.co) for v in ob.data.vertices])
    return out


result = {}
for p in sys.argv[1:]:
    try:
        result[p] = dump(p)
    except Exception as exc:  # an importer failure is a result too
        result[p] = {"error": str(exc)}
print("JSON" + json.dumps(result))
