"""Run with a Python that has bpy (``pip install bpy``): import each FBX named on the command line with Blender's
importer and print ``JSON`` + {path: {mesh object: world-space vertices (rest, Blender's Z-up metres)}} on one line.
Used by tests/io/fbx/test_fbx_blender.py; an importer failure is reported as {"error": ...}.

With ``--anim`` first: Blender's C++ importer (``wm.fbx_import``, bpy >= 4.5, built on ufbx; it reads ASCII
and 6.x files) and {path: {object: {"fps": fps, "fcurves": [[data_path, index, [[frame, value], ...]], ...]}}}
(tests/io/fbx/test_fbx_features.py)."""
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


def fcurves(action):
    """Every F-curve of a layered (Blender 4.4+) or flat action."""
    layers = getattr(action, "layers", None)
    if layers:
        return [c for layer in layers for strip in layer.strips for bag in strip.channelbags for c in bag.fcurves]
    return list(action.fcurves)


def dump_anim(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.fbx_import(filepath=path)
    scene = bpy.context.scene
    out = {}
    for ob in scene.objects:
        ad = ob.animation_data
        if ad is not None and ad.action is not None:
            out[ob.name] = {"fps": scene.render.fps / scene.render.fps_base, "fcurves": [
                [c.data_path, c.array_index, [list(k.co) for k in c.keyframe_points]] for c in fcurves(ad.action)]}
    return out


ANIM = sys.argv[1:2] == ["--anim"]
result = {}
for p in sys.argv[2 if ANIM else 1:]:
    try:
        result[p] = dump_anim(p) if ANIM else dump(p)
    except Exception as exc:  # an importer failure is a result too
        result[p] = {"error": str(exc)}
print("JSON" + json.dumps(result))
