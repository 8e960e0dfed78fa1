"""``animkit sample``: one time of a clip evaluated, written as an .npz of positions and matrices."""

from __future__ import annotations

import argparse
from pathlib import Path

from animkit.cli.common import UsageError, add_source, arguments, clip_warning, command, finite_float, open_scene, pick_animation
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


@command("sample", "evaluate a model at one time and write positions and matrices to .npz")
@arguments(_sample_args)
def cmd_sample(args: argparse.Namespace) -> int:
    import numpy as np

    from animkit.anim.evaluate import Frame, evaluate

    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    scene = open_scene(args)
    anim = pick_animation(scene, args)
    if args.terrain:  # the walk loops on across the hills: any time is inside it
        from animkit.demo.terrain import sample_terrain

        planted, meshes, terrain = sample_terrain(scene, anim, args.time)
        frame = Frame(args.time, planted.world[0], meshes)
    else:
        clip_warning(anim, args.time)
        frame = evaluate(scene, anim, args.time)
    arrays = {"node_world": frame.node_world, "node_names": np.array([n.name for n in scene.nodes], dtype=str),
              "time": np.float64(args.time)}
    if args.terrain:
        arrays.update(terrain_heights=terrain.heights, terrain_extent=np.array(terrain.extent))
    for i, mf in enumerate(frame.meshes):
        arrays[f"mesh_{i}_name"] = np.array(scene.meshes[mf.mesh].name)
        arrays[f"mesh_{i}_positions"] = mf.positions
        arrays[f"mesh_{i}_triangles"] = scene.meshes[mf.mesh].indices
        if mf.normals is not None:
            arrays[f"mesh_{i}_normals"] = mf.normals
    from animkit.io.atomic import atomic_file

    with atomic_file(out, overwrite=args.force) as tmp, open(tmp, "wb") as fh:  # np.savez would add .npz to a name
        np.savez(fh, **arrays)
    kind = "" if out.suffix.lower() == ".npz" else " (an .npz archive)"
    print(f"wrote {out}{kind}: {plural(len(frame.meshes), 'mesh', 'meshes')}, "
          f"{plural(frame.node_world.shape[0], 'node')} at t={args.time:g} s")
    return 0
