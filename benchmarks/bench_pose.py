"""Clip sampling + posing speed: a 64-joint clip, one character and a crowd of 1,000.

Each character is at its own clip time.  One pose = binary search of every
track, interpolation (slerp for the 64 rotations, lerp for the translations),
T @ R @ S, local -> world along the hierarchy and palette = world[joint] @
inverse_bind.  Compiled path: ``PosePlan.palettes`` (one parallel Numba kernel
over characters); NumPy fallback: the same call with backend="numpy"
(``world(sample(times))`` then ``skin_palette``).  Also the first-call
compilation time, cold and from Numba's on-disk cache.

    python benchmarks/bench_pose.py [--characters C] [--joints J] [--keys K] [--repeats R]

Prints a table and writes benchmarks/results/pose.json.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from _common import compile_line, compile_times, numba_modes, table, timeit, write_json
from animkit.anim.hierarchy import world_matrices
from animkit.anim.pose import PosePlan
from animkit.scene.model import Animation, Channel, Node, Sampler, Scene, Skin
from animkit.scene.transforms import compose, invert_affine, quat_from_axis_angle

SETUP = """
import numpy as np, sys
sys.path.insert(0, {bench!r})
from bench_pose import clip_scene
from animkit.anim.pose import PosePlan
scene = clip_scene(64, 30)
plan = PosePlan(scene, scene.animations[0])
times = np.linspace(0.0, 1.0, 1000)
def call():
    plan.palettes(times, 0)
"""


def clip_scene(num_joints: int = 64, keys: int = 30, seed: int = 0) -> Scene:
    """A skeleton of ``num_joints`` (a random tree, parents first) with a 1-second clip.

    Every joint has a LINEAR rotation track of ``keys`` keys (slerp); the root
    and every eighth joint also have a LINEAR translation track.  The skin binds
    all joints with the rest pose's inverse world matrices.
    """
    rng = np.random.default_rng(seed)
    nodes = [Node(f"joint{i}", -1 if i == 0 else int(rng.integers(max(0, i - 4), i)), rng.normal(scale=0.2, size=3))
             for i in range(num_joints)]
    times = np.linspace(0.0, 1.0, keys)
    samplers, channels = [], []
    for i in range(num_joints):
        angles = np.cumsum(rng.normal(scale=0.3, size=keys))
        samplers.append(Sampler(times, quat_from_axis_angle(rng.normal(size=3), angles), "LINEAR"))
        channels.append(Channel(len(samplers) - 1, i, "rotation"))
        if i % 8 == 0:
            samplers.append(Sampler(times, rng.normal(scale=0.2, size=(keys, 3)), "LINEAR"))
            channels.append(Channel(len(samplers) - 1, i, "translation"))
    scene = Scene(nodes=nodes, animations=[Animation("clip", samplers, channels)])
    bind_world = world_matrices(compose(*scene.rest_trs()), scene.parents)
    scene.skins.append(Skin(np.arange(num_joints), invert_affine(bind_world)))
    return scene


def measure(characters: int, joints: int, keys: int, repeats: int) -> list[dict]:
    scene = clip_scene(joints, keys)
    plan = PosePlan(scene, scene.animations[0])
    rng = np.random.default_rng(1)
    times = rng.uniform(0.0, 1.0, size=characters)
    one = times[:1].copy()
    out = np.empty((characters, joints, 4, 4))
    rows = []
    for label, mode in numba_modes():
        with mode():
            t1 = timeit(lambda: plan.palettes(one, 0), repeats * 20)
            tc = timeit(lambda: plan.palettes(times, 0, out=out), repeats)
            tw = timeit(lambda: plan.world_batch(times), repeats)
        rows.append({"path": label, "one_pose_us": t1, "crowd_ms": tc, "crowd_world_only_ms": tw})
    t1 = timeit(lambda: plan.palettes(one, 0, backend="numpy"), repeats * 2)
    tc = timeit(lambda: plan.palettes(times, 0, backend="numpy"), max(5, repeats // 3))
    tw = timeit(lambda: plan.world_batch(times, backend="numpy"), max(5, repeats // 3))
    rows.append({"path": "numpy", "one_pose_us": t1, "crowd_ms": tc, "crowd_world_only_ms": tw})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--characters", type=int, default=1000)
    parser.add_argument("--joints", type=int, default=64)
    parser.add_argument("--keys", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    rows = measure(args.characters, args.joints, args.keys, args.repeats)
    compile_s = compile_times(SETUP.format(bench=str(Path(__file__).resolve().parent)))
    print(f"sample + pose + palette, {args.joints}-joint clip ({args.keys} keys per track), {args.characters:,} characters")
    header = ["path", "one pose us (median / best)", f"{args.characters} characters ms (median / best)", "world only ms (best)"]
    body = [[r["path"], f"{r['one_pose_us']['median_s'] * 1e6:.1f} / {r['one_pose_us']['min_s'] * 1e6:.1f}",
             f"{r['crowd_ms']['median_s'] * 1e3:.2f} / {r['crowd_ms']['min_s'] * 1e3:.2f}",
             f"{r['crowd_world_only_ms']['min_s'] * 1e3:.2f}"] for r in rows]
    print(table([header] + body))
    print(compile_line(compile_s))
    path = write_json("pose", {"characters": args.characters, "joints": args.joints, "keys": args.keys,
                               "rows": rows, "first_call": compile_s})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
