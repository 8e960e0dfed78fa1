"""Vertex animation with one-hot weights: the (K,) frames form against the dense (K, M) matrix.

A mesh of V random vertices morphing through F frames (one morph target per
frame, one LINEAR key per frame, 30 fps).  ``compact``: ``Sampler.one_hot``
(what loaders and ``ops.bake`` make); ``dense``: the same weights as the (F, F)
float32 matrix (``dense_values()``), which costs F x F x 4 bytes; sampling reads
only its rows in play (before the one-hot change every sample converted all of
it to float64: about 17 ms a frame at F = 3,000 on a 2-core machine).  Times
``animkit.evaluate(scene, anim, t)`` as a caller writes it (a new PosePlan per
call) and with one PosePlan reused, at random clip times, plus the Scene's bytes.

    python benchmarks/bench_onehot.py [--frames F ...] [--vertices V] [--repeats R]

Prints a table and writes benchmarks/results/onehot.json.
"""

from __future__ import annotations

import argparse

import numpy as np

from _common import table, timeit, write_json
from animkit import evaluate
from animkit.anim.pose import PosePlan
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene


def scenes(num_frames: int, num_vertices: int) -> dict[str, Scene]:
    """The compact and the dense form of one F-frame vertex animation."""
    rng = np.random.default_rng(0)
    mesh = Mesh("m", rng.normal(size=(num_vertices, 3)), np.zeros((0, 3)),
                morph_targets=rng.normal(0.0, 0.1, (num_frames, num_vertices, 3)))
    compact = Sampler.one_hot(np.arange(num_frames) / 30.0, np.arange(num_frames), num_frames, "LINEAR")
    forms = {"compact": compact, "dense": Sampler(compact.times, compact.dense_values(), "LINEAR")}
    return {name: Scene([Node("n", mesh=0)], [mesh], animations=[Animation("a", [s], [Channel(0, 0, "weights")])])
            for name, s in forms.items()}


def measure(num_frames: int, num_vertices: int, repeats: int) -> list[dict]:
    times = iter(np.random.default_rng(1).uniform(0.0, (num_frames - 1) / 30.0, 10 * repeats + 100))
    rows = []
    for name, scene in scenes(num_frames, num_vertices).items():
        anim = scene.animations[0]
        plan = PosePlan(scene, anim)
        fresh = timeit(lambda scene=scene, anim=anim: evaluate(scene, anim, float(next(times))), repeats)
        reused = timeit(lambda scene=scene, anim=anim, plan=plan: evaluate(scene, anim, float(next(times)), plan),
                        repeats)
        rows.append({"form": name, "frames": num_frames, "vertices": num_vertices,
                     "scene_bytes": scene.memory_bytes(), "animation_bytes": anim.nbytes(),
                     "evaluate_median_s": fresh["median_s"], "evaluate_min_s": fresh["min_s"],
                     "evaluate_plan_median_s": reused["median_s"], "evaluate_plan_min_s": reused["min_s"]})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[300, 3000])
    parser.add_argument("--vertices", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    rows = [r for f in args.frames for r in measure(f, args.vertices, args.repeats)]
    header = ["form", "frames", "vertices", "scene bytes", "animation bytes", "evaluate ms (median / best)",
              "with a PosePlan ms (median / best)"]
    body = [[r["form"], f"{r['frames']:,}", f"{r['vertices']:,}", f"{r['scene_bytes']:,}", f"{r['animation_bytes']:,}",
             f"{r['evaluate_median_s'] * 1e3:.3f} / {r['evaluate_min_s'] * 1e3:.3f}",
             f"{r['evaluate_plan_median_s'] * 1e3:.3f} / {r['evaluate_plan_min_s'] * 1e3:.3f}"] for r in rows]
    print("animkit.evaluate of an F-frame vertex animation: one-hot frames vs the dense (F, F) weights")
    print(table([header] + body))
    path = write_json("onehot", {"rows": rows})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
