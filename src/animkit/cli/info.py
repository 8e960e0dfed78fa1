"""``animkit info``: what a model holds (meshes, skeleton, clips, materials, memory, the source format's details)."""

from __future__ import annotations

import argparse
from typing import Any

from animkit.cli.common import add_json, add_player_options, add_source, arguments, command, open_scene, print_json
from animkit.cli.tables import plural, print_table


def _info_args(p: argparse.ArgumentParser) -> None:
    add_source(p)
    add_player_options(p)
    add_json(p)


@command("info", "describe a model: meshes, skeleton, animations, materials, memory")
@arguments(_info_args)
def cmd_info(args: argparse.Namespace) -> int:
    from animkit.info import describe

    scene = open_scene(args)
    info = describe(scene)
    if args.json:
        print_json(info)
        return 0
    name = "demo character" if args.demo else args.file
    joints = " + ".join(f"{s['num_joints']:,}" for s in info["skins"])
    skins = plural(len(info["skins"]), "skin") + (f" of {joints} joints" if joints else "")
    print(f"{name}: {info['format']}, {plural(info['num_nodes'], 'node')}, {skins}, "
          f"{info['memory_bytes']:,} bytes of arrays")
    if info["meshes"]:
        print_table("meshes", ["name", "vertices", "triangles", "normals", "uvs", "skinned", "morph targets"],
                    [[m["name"], m["num_vertices"], m["num_triangles"], m["has_normals"], m["has_uvs"],
                      m["skinned"], m["num_morph_targets"]] for m in info["meshes"]])
    if info["animations"]:
        print_table("animations", ["name", "duration s", "channels", "keys"],
                    [[a["name"], a["duration_s"], a["num_channels"], a["num_keys"]]
                     for a in info["animations"]])
    if info["materials"]:
        print_table("materials", ["name", "textures"],
                    [[m["name"], ", ".join(f"{k}: {v}" for k, v in m["textures"].items()) or "-"]
                     for m in info["materials"]])
    if scene.source is not None:
        for key, value in scene.source.text_sections().items():
            _print_detail(key, value)
        if scene.source.changes:
            print_table("dropped or converted", ["what", "count", "action", "reason"],
                        [[c.what, c.count, c.action, c.reason] for c in scene.source.changes])
    return 0


def _print_detail(key: str, value: Any) -> None:
    if isinstance(value, list) and value and isinstance(value[0], dict):
        headers = list(value[0].keys())
        print_table(key, headers, [[row.get(h, "") for h in headers] for row in value])
    elif isinstance(value, dict):
        print_table(key, ["what", "value"], [[k, v] for k, v in value.items()])
    else:
        print(f"{key}: {value}")
