"""Instruction counts of the runtime's rows against the C references, under ``valgrind --tool=callgrind``.

Wall time on the shared 2-core machine moves by 30 % or more with the other jobs; the
instructions executed do not.  This script re-runs itself under callgrind, with collection
on only inside ``map_next`` (each candidate is called as ``list(map(fn, range(n)))``, so
everything its calls execute is counted, the Python glue included) and a profile dump after
each ``time.sleep(0)`` (one per candidate).  It prints instructions per call and the ratio
to the row's reference.  Instructions are not time (a cache miss costs no instruction, a
division costs one): read these ratios beside the interleaved best-of-N ratios of
``bench_runtime.py``.

    python benchmarks/callgrind_runtime.py          # about 3 minutes (valgrind runs Python ~50x slower)

Writes benchmarks/results/runtime_callgrind.json.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import corpus, table, write_json  # noqa: E402

#: (row title, reference candidate, [(candidate, label)]) in the order the child calls them
ROWS = [
    ("anchor pose, 64 joints, +1/60 s per call (animkit slerp, C nlerp)", "clip_sample",
     [("player", "Player.evaluate")]),
    ("crowd 1,000 x 64 joints, +1/60 s per call, 1 thread", "clip_sample_batch",
     [("rows", 'Player.pose_batch(world="3x4")'), ("world44", "Player.pose_batch (4x4 float64 world)")]),
    ("crowd 1,000 x 64 joints, new random times every call, 1 thread", "clip_sample_batch random",
     [("rows random", 'Player.pose_batch(world="3x4")')]),
    ("skin 100k x 4, positions + normals, 1 thread", "lbs_v4", [("skin job", "bound skinning job (Player)")]),
    ("dual-quaternion skin 100k x 4", "dqs", [("dqs job", "bound DQS job")]),
    ("frame lerp 10k vertices (vs a copy of the output's bytes)", "copy_f32", [("frame_lerp", "frame_lerp(out=)")]),
    ("demo walk: explicit (baked, frame lerp) vs skeletal, positions + normals", "skeletal",
     [("explicit", "explicit Player.evaluate")]),
]


def child() -> None:
    """Under callgrind: set everything up (not counted), then each candidate n times inside map()."""
    import ctypes

    sys.path.insert(0, str(corpus().parent / "bench"))
    import cref

    from animkit.anim import kernels
    from animkit.anim.morph import frame_lerp
    from animkit.anim.player import Player
    from animkit.demo.character import build_character
    from animkit.ops.bake import bake
    from bench_runtime import anchor_scene

    lib, ext = cref.CLib(), cref.CExtra()
    c = cref.make_clip()
    player = Player(anchor_scene(c))
    world, skin = np.zeros((1, 64, 12), np.float32), np.zeros((1, 64, 12), np.float32)
    t1 = np.array([3.3], np.float32)

    def tick() -> float:
        t1[0] = t1[0] + np.float32(1 / 60) if t1[0] < 9.0 else np.float32(0.5)
        return float(t1[0])

    c_one = lib.bind_clip_batch(c, t1, world, skin, threads=1)
    ts = np.random.default_rng(0).uniform(0, 9, 1000).astype(np.float32)
    t64 = ts.astype(np.float64)
    cw, cs = np.zeros((1000, 64, 12), np.float32), np.zeros((1000, 64, 12), np.float32)
    c_batch = lib.bind_clip_batch(c, ts, cw, cs, threads=1)
    draw = np.random.default_rng(1)

    def advance() -> None:
        ts[:] += np.float32(1 / 60)
        np.subtract(ts, np.float32(9.0), out=ts, where=ts > 9.0)
        t64[:] = ts

    def shuffle() -> None:
        ts[:] = draw.uniform(0, 9, 1000)
        t64[:] = ts

    mesh, M = cref.make_mesh(100_000), cref.make_matrices()
    opos, onrm = np.zeros((100_000, 3), np.float32), np.zeros((100_000, 3), np.float32)
    c_lbs = lib.bind_lbs(mesh, M, opos, onrm, threads=1, fn="lbs_v4")
    apos, anrm = np.zeros_like(opos), np.zeros_like(onrm)
    job = kernels.skin_job(mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], M, apos, anrm)
    dq_scratch = np.zeros((64, 8), np.float32)  # cref binds raw pointers: the array must outlive the call
    c_dqs = lib.bind_dqs(mesh, M, dq_scratch, opos, onrm, threads=1)
    job_dq = kernels.skin_job(mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], M, apos, anrm, "dqs")
    frames = np.random.default_rng(2).normal(size=(2, 10_000, 3)).astype(np.float32)
    out = np.zeros((10_000, 3), np.float32)
    src, dst = ctypes.c_void_p(frames[0].ctypes.data), ctypes.c_void_p(out.ctypes.data)
    demo = build_character()
    walk = demo.animation("walk")
    sk, ex = Player(demo, walk), Player(bake(demo, walk, fps=30.0))
    t = 0.5 * walk.duration + 0.013
    dt = [t]

    def demo_t() -> float:
        dt[0] = (dt[0] + 1 / 60) % walk.duration
        return dt[0]

    calls = {
        "clip_sample": (50, lambda _: (tick(), c_one())), "player": (50, lambda _: player.evaluate(tick())),
        "clip_sample_batch": (3, lambda _: (advance(), c_batch())),
        "rows": (3, lambda _: (advance(), player.pose_batch(t64, 1, "3x4"))),
        "world44": (3, lambda _: (advance(), player.pose_batch(t64, 1))),
        "clip_sample_batch random": (3, lambda _: (shuffle(), c_batch())),
        "rows random": (3, lambda _: (shuffle(), player.pose_batch(t64, 1, "3x4"))),
        "lbs_v4": (2, lambda _: c_lbs()), "skin job": (2, lambda _: job.run(1)),
        "dqs": (2, lambda _: c_dqs()), "dqs job": (2, lambda _: job_dq.run(1)),
        "copy_f32": (50, lambda _: ext.lib.copy_f32(30_000, src, dst)),
        "frame_lerp": (50, lambda _: frame_lerp(frames, 0, 1, 0.4, out=out)),
        "skeletal": (50, lambda _: sk.evaluate(demo_t())), "explicit": (50, lambda _: ex.evaluate(demo_t())),
    }
    order = []
    for name, (n, fn) in calls.items():
        fn(0)  # warm: buffers made, caches of the player filled
        list(map(fn, range(n)))
        time.sleep(0)  # callgrind dumps the counts of this candidate
        order.append((name, n))
    print("CANDIDATES " + json.dumps(order))


def totals(folder: Path) -> list[int]:
    """Instruction totals of the dumps, in dump order (the part file named .1, .2, ...)."""
    parts = sorted(folder.glob("cg.out.*"), key=lambda p: int(p.name.rsplit(".", 1)[1]))
    out = []
    for p in parts:
        for line in p.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                out.append(int(line.split()[1]))
                break
    return out


def main() -> None:
    if "--child" in sys.argv:
        child()
        return
    if shutil.which("valgrind") is None:
        sys.exit("valgrind is not installed")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONHASHSEED="0", OMP_NUM_THREADS="1")
        cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--toggle-collect=map_next",
               "--dump-after=time_sleep", f"--callgrind-out-file={tmp}/cg.out", sys.executable, __file__, "--child"]
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
        line = next((x for x in res.stdout.splitlines() if x.startswith("CANDIDATES ")), None)
        if res.returncode != 0 or line is None:
            sys.exit(f"the callgrind run failed:\n{res.stderr[-3000:]}")
        order = json.loads(line.split(" ", 1)[1])
        counts = totals(Path(tmp))
    if len(counts) < len(order):
        sys.exit(f"expected {len(order)} dumps, found {len(counts)}")
    per_call = {name: counts[k] / n for k, (name, n) in enumerate(order)}
    rows = [["what", "instructions per call", "x reference"]]
    for title, ref, names in ROWS:
        rows.append([title, "", ""])
        rows.append([f"  {ref} (reference)", f"{per_call[ref]:,.0f}", "1.00"])
        for key, label in names:
            rows.append([f"  {label}", f"{per_call[key]:,.0f}", f"{per_call[key] / per_call[ref]:.2f}"])
    print(table(rows))
    print("wrote", write_json("runtime_callgrind", {"instructions_per_call": per_call}))


if __name__ == "__main__":
    main()
