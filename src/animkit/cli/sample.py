"""``animkit sample``: one time of a clip evaluated, written as an .npz of positions and matrices."""

from __future__ import annotations

import argparse
from pathlib import Path

from animkit.cli.common import (
    UsageError,
    add_json,
    add_player_options,
    add_source,
    arguments,
    clip_warning,
    command,
    finite_float,
    open_scene,
    pick_animation,
    print_json,
    written,
)
from animkit.cli.tables import plural


def _sample_args(p: argparse.ArgumentParser) -> None:
    add_source(p)
    p.add_argument("--animation", help="animation name or index (default: the first)")
    p.add_argument("--legs", help="Quake 3 player: legs clip (e.g. LEGS_RUN), combined with --torso")
    p.add_argument("--torso", help="Quake 3 player: torso clip (e.g. TORSO_ATTACK), combined with --legs")
    p.add_argument("--time", type=finite_float, required=True, help="clip time in seconds")
    p.add_argument("-o", "--out", required=True, help="output file, written as .npz (node_world, node_names, "
                   "mesh_<i>_positions / _normals / _triangles / _name)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.add_argument("--terrain", action="store_true",
                   help="walk the clip across the demo's hills, feet adapted by IK (adds terrain_heights/_extent)")
    add_player_options(p)
    add_json(p)


@command("sample", "evaluate a model at one time and write positions and matrices to .npz")
@arguments(_sample_args)
def cmd_sample(args: argparse.Namespace) -> int:
    import time

    from animkit.sample import count_meshes, pose_arrays, write_npz

    started = time.perf_counter()
    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    scene = open_scene(args)
    loaded = time.perf_counter()
    anim = pick_animation(scene, args)
    if not args.terrain:
        clip_warning(anim, args.time)
    loaded_anim = time.perf_counter()
    arrays = pose_arrays(scene, anim, args.time, terrain=args.terrain)
    evaluated = time.perf_counter()
    write_npz(out, arrays, force=args.force)
    if args.json:
        done = time.perf_counter()
        meshes = count_meshes(arrays)
        print_json({
            "command": "sample", "source": "demo character" if args.demo else args.file, "files": written([out]),
            "animation": anim.name if anim is not None else None, "time_s": args.time, "terrain": args.terrain,
            "nodes": int(arrays["node_world"].shape[0]), "meshes": meshes,
            "vertices": sum(int(arrays[f"mesh_{i}_positions"].shape[0]) for i in range(meshes)),
            "triangles": sum(int(arrays[f"mesh_{i}_triangles"].shape[0]) for i in range(meshes)),
            "arrays": sorted(arrays),
            "seconds": {"load": round(loaded - started, 4), "evaluate": round(evaluated - loaded_anim, 4),
                        "write": round(done - evaluated, 4), "total": round(done - started, 4)},
        })
        return 0
    kind = "" if out.suffix.lower() == ".npz" else " (an .npz archive)"
    print(f"wrote {out}{kind}: {plural(count_meshes(arrays), 'mesh', 'meshes')}, "
          f"{plural(arrays['node_world'].shape[0], 'node')} at t={args.time:g} s")
    return 0
