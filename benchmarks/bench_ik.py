"""Inverse kinematics per frame for a crowd: 1,000 demo characters, 2 legs each, on the demo hills.

Rows (NumPy; each character at its own clip time and place on the hills):
  two_bone_ik 2,000 legs   ``two_bone_ik`` alone on (1000, 2) legs: world matrices in, corrections out.
  aim 1,000 heads          ``aim`` alone on 1,000 heads.
  fabrik 1,000 x 4 joints  ``fabrik`` on 1,000 four-joint chains (32 iterations at most).
  foot placement 1,000     ``FootPlanter.solve``: the whole post-process on sampled poses (terrain
                           under the feet, pelvis envelope, two-bone IK, feet on the normal, the
                           hierarchy walked twice).
  sample 1,000             ``PosePlan.sample`` + ``world`` of the same characters, for scale.
  foot placement 1         ``FootPlanter.solve`` for one character (per-call overhead).

    python benchmarks/bench_ik.py [--characters 1000] [--repeats 15]

The jobs are timed round-robin (all see the same load on a shared machine); besides milliseconds
per frame and microseconds per character it prints each job's cost per character as a multiple of
sampling the clip (``x sample``), the figure that holds from one machine load to the next.
Writes benchmarks/results/ik.json.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import SRC, table, write_json  # noqa: E402

sys.path.insert(0, str(SRC))
from animkit.anim.ik import aim, fabrik, two_bone_ik  # noqa: E402
from animkit.demo.terrain import terrain_walk, walk_clock  # noqa: E402


def crowd(planter, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Clip times (C,) and clip origins (C, 3) scattered over the hills."""
    rng = np.random.default_rng(seed)
    clip, offsets = walk_clock(planter, rng.uniform(0.0, 3.0, count))
    offsets[:, 0] += rng.uniform(-0.8, 0.8, count)
    return clip, offsets


def interleaved(jobs: dict, repeats: int) -> dict[str, dict[str, float]]:
    """Median and minimum seconds of each job, timed round-robin so that all see the same machine load."""
    for fn in jobs.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in jobs}
    for _ in range(repeats):
        for name, fn in jobs.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: {"median_s": float(np.median(t)), "min_s": float(np.min(t))} for name, t in times.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--characters", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args(argv)
    count, repeats = args.characters, args.repeats
    planter = terrain_walk()
    clip, offsets = crowd(planter, count)
    pose = planter.plan.sample(clip)
    world = planter.plan.world(pose)
    legs = world[:, np.stack([planter.hips, planter.knees, planter.ankles], axis=-1)]  # (C, 2, 3, 4, 4)
    targets = legs[:, :, 2, :3, 3] + [0.0, 0.05, 0.02]
    head = world[:, planter.scene.node_index("head")]
    chain = np.cumsum(np.tile([[0.0, -0.2, 0.05]], (count, 4, 1)), axis=1)
    one_pose = planter.plan.sample(clip[:1])
    jobs = {
        "two_bone_ik": (lambda: two_bone_ik(legs[:, :, 0], legs[:, :, 1], legs[:, :, 2], targets,
                                            mid_axis=planter.knee_axes), count),
        "aim": (lambda: aim(head, head[:, :3, 3] + [1.0, 0.2, 2.0]), count),
        "fabrik": (lambda: fabrik(chain, chain[:, 0] + [0.1, -0.4, 0.3]), count),
        "foot_placement": (lambda: planter.solve(pose, clip, offsets), count),
        "sample": (lambda: planter.plan.world(planter.plan.sample(clip)), count),
        "foot_placement_1": (lambda: planter.solve(one_pose, clip[:1], offsets[0]), 1),
    }
    seconds = interleaved({name: fn for name, (fn, _) in jobs.items()}, repeats)
    results = {}
    for name, (_, n) in jobs.items():
        t = seconds[name]
        results[name] = {"characters": n, "ms_per_frame": t["median_s"] * 1e3, "min_ms_per_frame": t["min_s"] * 1e3,
                         "us_per_character": t["median_s"] * 1e6 / n, "min_us_per_character": t["min_s"] * 1e6 / n,
                         "x_sample": t["median_s"] / seconds["sample"]["median_s"] * count / n}
    rows = [["job", "characters", "ms / frame (median)", "ms / frame (min)", "us / character (median)",
             "x sample (per character)"]]
    for name, r in results.items():
        rows.append([name, str(r["characters"]), f"{r['ms_per_frame']:.2f}", f"{r['min_ms_per_frame']:.2f}",
                     f"{r['us_per_character']:.1f}", f"{r['x_sample']:.2f}"])
    print(table(rows))
    path = write_json("ik", {"characters": count, "legs_per_character": len(planter.legs), "results": results})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
