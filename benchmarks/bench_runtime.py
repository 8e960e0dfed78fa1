"""The runtime's cost against plain C doing the same work, timed interleaved in one run.

Every row times animkit and a C reference kernel of ``../shared/bench`` (``cref.py``;
gcc -O3 -march=native, OpenMP) round-robin in the same process, so both see the same
machine noise, and prints the ratio animkit / C: of the wall-time medians, of the
wall-time minima (best of N: the better estimate on a busy machine), and, for
one-thread rows, of the minima of the calling thread's CPU time (``time.thread_time``:
not inflated while another process holds the core; on the two-thread crowd and skinning
rows the busiest thread's CPU time, from the scheduler's per-thread clocks).  Beside each compiled row the
NumPy fallback (``backend="numpy"``) is timed against the same reference.

Rows (the goals of the runtime engine):
  anchor pose      one 64-joint pose of the anchor clip (T, R, S x 301 jittered keys):
                   ``Player.evaluate`` (sample + hierarchy + palettes) vs ``clip_sample``
                   (one character of ``clip_sample_batch``), the time a game frame later each call.
                   animkit slerps rotations, the C reference nlerps (said in the row).
  crowd 1000       1,000 characters each at its own time: ``Player.pose_batch`` vs
                   ``clip_sample_batch``, 1 and 2 threads.  The times advance by a game frame
                   (1/60 s) before every call of either side; ``world="3x4"`` writes what the
                   C reference writes (float32 world rows and palettes), the default (4, 4)
                   float64 world is beside it.  A last row draws new random times every call
                   (no key interval is reused: the search's worst case).  The crowd's
                   milliseconds are printed too, beside the wall time: the CPU time of the busiest
                   thread per call (from the scheduler's per-thread clocks), which is what the
                   call takes when each of its threads has a core, so that the absolute goal
                   (under 10 ms) can be read on a machine that other jobs load.
  skin 100k        linear blend skinning of 100,000 vertices x 4 influences, positions +
                   normals, rigid palette: a bound skinning job vs ``lbs_v4``; the one-call
                   ``linear_blend`` beside it; a non-rigid palette vs ``lbs_pos_nrm_it``.
  dqs 100k         dual-quaternion skinning, the same mesh, vs ``dqs``.
  frame lerp 10k   ``frame_lerp(frames, i0, i1, a, out=)`` vs a C copy of the output's bytes.
  BCN evaluate     ``Player.evaluate`` and ``animkit.evaluate`` on BCN_Epileptic.X (3 meshes,
                   one skin, 3,014 vertices, 57 nodes) vs ``clip_sample`` (64 joints) +
                   ``lbs_v4`` on as many vertices (4 influences; BCN has 3).
  demo             explicit playback (the walk baked to frames) vs skeletal, both Players.
  baked 3,000      a vertex animation of 3,000 frames vs 300 frames (per-frame cost ratio).

    python benchmarks/bench_runtime.py [--quick] [--no-numpy]

Prints a table and writes benchmarks/results/runtime.json.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import corpus, table, write_json  # noqa: E402

sys.path.insert(0, str(corpus().parent / "bench"))
import cref  # noqa: E402

import animkit  # noqa: E402
from animkit.anim import kernels  # noqa: E402
from animkit.anim.morph import frame_lerp  # noqa: E402
from animkit.anim.player import Player  # noqa: E402
from animkit.anim.skinning import dual_quaternion, linear_blend  # noqa: E402
from animkit.scene.model import Animation, Channel, Mesh, Node, Sampler, Scene, Skin  # noqa: E402


def anchor_scene(c: dict) -> Scene:
    """The anchor clip of cref.make_clip as a Scene: 64 joints, one T, R, S LINEAR track each, a skin and a
    three-vertex mesh bound to it (the palettes are written only for skins that a mesh uses)."""
    parents = c["parent"]
    nodes = [Node(f"j{i}", int(p)) for i, p in enumerate(parents)]
    samplers, channels = [], []
    for j in range(len(nodes)):
        for k, (path, values) in enumerate((("translation", c["tv"][j]), ("rotation", c["rv"][j]), ("scale", c["sv"][j]))):
            samplers.append(Sampler(c["times"][k, j].astype(np.float64), values, "LINEAR"))
            channels.append(Channel(len(samplers) - 1, j, path))
    ib = np.zeros((len(nodes), 4, 4), np.float32)
    ib[:, :3, :] = c["ib"]
    ib[:, 3, 3] = 1.0
    # a one-triangle mesh on the skin, so that the Player writes the 64 skin matrices, as the C reference does
    tri = Mesh("tri", positions=np.eye(3, dtype=np.float32), indices=np.array([[0, 1, 2]]),
               joints=np.array([[0], [31], [63]], np.uint16), weights=np.ones((3, 1), np.float32))
    nodes.append(Node("tri", -1, mesh=0, skin=0))
    return Scene(nodes=nodes, meshes=[tri], skins=[Skin(np.arange(len(nodes) - 1), ib)],
                 animations=[Animation("anchor", samplers, channels)])


def thread_clocks() -> dict[str, tuple[int, int]] | None:
    """Per thread of this process: (ns it ran on a CPU, ns it was runnable but waited for one), from
    ``/proc/self/task/*/schedstat`` (Linux); None where that is not readable."""
    try:
        tids = os.listdir("/proc/self/task")
    except OSError:
        return None
    out = {}
    for tid in tids:
        try:
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                run, wait = f.read().split()[:2]
        except (OSError, ValueError):
            continue
        out[tid] = (int(run), int(wait))
    return out or None


def cpu_ticks() -> tuple[int, int] | None:
    """(all, steal) clock ticks of the machine's CPUs so far, from /proc/stat (Linux), else None: steal is
    the time a virtual machine's CPUs were runnable but the host ran something else, which no clock of
    the guest's threads can tell from running."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    return (sum(fields[:8]), fields[7]) if len(fields) >= 8 else None


def interleaved(fns: dict, rounds: int, per_round_time: float, warmup: int = 2, per_thread: bool = False) -> dict:
    """cref.interleaved's round-robin, recording per call the wall time and the calling thread's CPU time.

    Returns name -> {ns_median, ns_min (wall), cpu_ns_median, cpu_ns_min}.  ``per_thread``: also, from every
    thread's scheduler clocks read before and after each call (outside the timed span), the CPU time of
    the busiest thread (``busy_ns_*``: what the call takes when each of its threads has a core: OpenMP
    threads spin at the barrier, so a thread waiting for the others counts as busy), the CPU time of all
    threads (``total_ns_*``) and the longest wait of a runnable thread for a core (``wait_ns_median``).
    """
    for f in fns.values():
        for _ in range(warmup):
            f()
    wall: dict = {k: [] for k in fns}
    cpu: dict = {k: [] for k in fns}
    busy: dict = {k: [] for k in fns}
    total: dict = {k: [] for k in fns}
    wait: dict = {k: [] for k in fns}
    per_thread = per_thread and thread_clocks() is not None
    for _ in range(rounds):
        for k, f in fns.items():
            end, n = time.perf_counter() + per_round_time, 0
            while n < 2 or (time.perf_counter() < end and n < 500):
                s0 = thread_clocks() if per_thread else None
                c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
                f()
                wall[k].append(time.perf_counter_ns() - w0)
                cpu[k].append(time.thread_time_ns() - c0)
                s1 = thread_clocks() if s0 is not None else None
                if s0 is not None and s1 is not None:
                    d = [(s1[t][0] - s0[t][0], s1[t][1] - s0[t][1]) for t in s1 if t in s0]
                    busy[k].append(max(r for r, _ in d))
                    total[k].append(sum(r for r, _ in d))
                    wait[k].append(max(w for _, w in d))
                n += 1
    out = {k: {"ns_median": float(np.median(wall[k])), "ns_min": float(np.min(wall[k])),
               "cpu_ns_median": float(np.median(cpu[k])), "cpu_ns_min": float(np.min(cpu[k]))} for k in fns}
    for k in fns:
        if busy[k]:
            out[k].update(busy_ns_min=float(np.min(busy[k])), busy_ns_median=float(np.median(busy[k])),
                          total_ns_min=float(np.min(total[k])), total_ns_median=float(np.median(total[k])),
                          wait_ns_median=float(np.median(wait[k])))
    return out


def rows_for(stats: dict, ref: str, names: list[tuple[str, str]], cpu: bool = True) -> list[list[str]]:
    """Table rows: label, median us, ratio of medians, ratio of minima (the better estimate on a busy machine),
    ratio of CPU-time minima: the calling thread's on one-thread rows, the busiest thread's where the work
    runs on several and ``interleaved(per_thread=True)`` measured it ("-" where it did not)."""
    clock = "cpu_ns_min" if cpu else "busy_ns_min"
    has = clock in stats[ref]
    base, floor = stats[ref]["ns_median"], stats[ref]["ns_min"]
    out = [[f"  C {ref}", f"{base / 1e3:.1f}", "1.00", "1.00", "1.00" if has else "-"]]
    for key, label in names:
        if key in stats:
            m, lo = stats[key]["ns_median"], stats[key]["ns_min"]
            c = f"{stats[key][clock] / stats[ref][clock]:.2f}" if has and clock in stats[key] else "-"
            out.append([f"  {label}", f"{m / 1e3:.1f}", f"{m / base:.2f}", f"{lo / floor:.2f}", c])
    return out


def keep(stats: dict) -> dict:
    """The JSON form of one row's stats (ns)."""
    extra = ("busy_ns_min", "busy_ns_median", "total_ns_min", "total_ns_median", "wait_ns_median")
    return {k: {"median": v["ns_median"], "min": v["ns_min"], "cpu_min": v["cpu_ns_min"],
                **{e.replace("_ns", ""): v[e] for e in extra if e in v}} for k, v in stats.items()}


def absolute_rows(title: str, stats: dict, labels: dict[str, str]) -> list[list[str]]:
    """Milliseconds of one crowd row: wall best / median, the busiest thread's CPU time best / median, all
    threads' CPU median and the median longest wait for a core (``interleaved(per_thread=True)``)."""
    out = [[title, "", "", "", "", "", ""]]
    for key, label in labels.items():
        v = stats.get(key)
        if v is None:
            continue
        ms = [v["ns_min"], v["ns_median"], v.get("busy_ns_min"), v.get("busy_ns_median"), v.get("total_ns_median"),
              v.get("wait_ns_median")]
        out.append([f"  {label}", *("-" if x is None else f"{x / 1e6:.2f}" for x in ms)])
    return out


def run(quick: bool, numpy_too: bool) -> tuple[list[list[str]], dict]:
    lib, ext = cref.CLib(), cref.CExtra()
    rounds = 3 if quick else 5
    per = 0.04 if quick else 0.08
    rows: list[list[str]] = [["what", "median us", "x C (median)", "x C (min)", "x C (CPU min)"]]
    results: dict = {}

    absolute: list[list[str]] = [["crowd (ms)", "wall best", "wall median", "busiest thread CPU best",
                                  "busiest thread CPU median", "all threads CPU median", "wait for a core median"]]

    def bench(title: str, fns: dict, ref: str, names: list[tuple[str, str]], threads: int = 1,
              per_thread: bool = False) -> dict:
        stats = interleaved(fns, rounds=rounds, per_round_time=per, per_thread=per_thread)
        results[title] = keep(stats)
        rows.append([title, "", "", "", ""])
        rows.extend(rows_for(stats, ref, names, cpu=threads == 1))
        return stats

    # ---- anchor pose and crowd
    c = cref.make_clip()
    scene = anchor_scene(c)
    player = Player(scene)
    world, skin = np.zeros((64, 12), np.float32), np.zeros((64, 12), np.float32)
    t1 = np.array([3.3], np.float32)

    def tick() -> float:  # one character's clip time, a game frame later (both sides read t1)
        t1[0] = t1[0] + np.float32(1 / 60) if t1[0] < 9.0 else np.float32(0.5)
        return float(t1[0])

    c_one = lib.bind_clip_batch(c, t1, world[None], skin[None], threads=1)  # clip_sample at t1[0]
    fns = {"clip_sample": lambda: (tick(), c_one()), "player": lambda: player.evaluate(tick())}
    if numpy_too:
        slow = Player(scene, backend="numpy")
        fns["numpy"] = lambda: slow.evaluate(tick())
    bench("anchor pose, 64 joints, +1/60 s per call (animkit slerp, C nlerp)", fns, "clip_sample",
          [("player", "Player.evaluate"), ("numpy", "NumPy fallback")])
    ts = np.random.default_rng(0).uniform(0, 9, 1000).astype(np.float32)
    t64 = ts.astype(np.float64)
    cw, cs = np.zeros((1000, 64, 12), np.float32), np.zeros((1000, 64, 12), np.float32)

    def advance() -> None:  # a game frame for every character (both sides read these arrays)
        ts[:] += np.float32(1 / 60)
        np.subtract(ts, np.float32(9.0), out=ts, where=ts > 9.0)
        t64[:] = ts

    player44 = Player(scene)  # a Player of its own: one that switches layouts rebuilds its buffers (and key cursors)
    for th in (1, 2):
        c_batch = lib.bind_clip_batch(c, ts, cw, cs, threads=th)
        fns = {f"batch_{th}": lambda c_batch=c_batch: (advance(), c_batch()),
               "rows": lambda th=th: (advance(), player.pose_batch(t64, threads=th, world="3x4")),
               "player": lambda th=th: (advance(), player44.pose_batch(t64, threads=th))}
        if numpy_too and th == 1:
            fns["numpy"] = lambda: (advance(), slow.pose_batch(t64, world="3x4"))
        title = f"crowd 1,000 x 64 joints, +1/60 s per call, {th} thread{'s' if th > 1 else ''}"
        stats = bench(title, fns, f"batch_{th}",
                      [("rows", 'Player.pose_batch(world="3x4")'), ("player", "Player.pose_batch (4x4 float64 world)"),
                       ("numpy", "NumPy fallback")], threads=th, per_thread=True)
        absolute.extend(absolute_rows(title, stats, {f"batch_{th}": "C clip_sample_batch",
                                                     "rows": 'Player.pose_batch(world="3x4")',
                                                     "player": "Player.pose_batch (4x4 float64 world)"}))
    draw = np.random.default_rng(1)

    def shuffle() -> None:  # new random times: no character's key interval is reused
        ts[:] = draw.uniform(0, 9, 1000)
        t64[:] = ts

    c_batch = lib.bind_clip_batch(c, ts, cw, cs, threads=1)
    bench("crowd 1,000 x 64 joints, new random times every call, 1 thread",
          {"batch_1": lambda: (shuffle(), c_batch()), "rows": lambda: (shuffle(), player.pose_batch(t64, 1, "3x4"))},
          "batch_1", [("rows", 'Player.pose_batch(world="3x4")')])

    # ---- skinning
    n = 100_000
    mesh = cref.make_mesh(n)
    M = cref.make_matrices()
    opos, onrm = np.zeros((n, 3), np.float32), np.zeros((n, 3), np.float32)
    apos, anrm = np.zeros_like(opos), np.zeros_like(onrm)
    pal44 = np.zeros((64, 4, 4))
    pal44[:, :3, :] = M
    pal44[:, 3, 3] = 1.0
    for th in (1, 2):
        job = kernels.skin_job(mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], M, apos, anrm)
        fns = {f"lbs_v4_{th}": lib.bind_lbs(mesh, M, opos, onrm, threads=th, fn="lbs_v4"),
               "job": lambda job=job, th=th: job.run(th)}
        if th == 1:
            fns["linear_blend"] = lambda: linear_blend(mesh["pos"], mesh["jidx"], mesh["w"], pal44, mesh["nrm"])
        if numpy_too and th == 1:
            fns["numpy"] = lambda: linear_blend(mesh["pos"], mesh["jidx"], mesh["w"], pal44, mesh["nrm"], backend="numpy")
        bench(f"skin 100k x 4, positions + normals, {th} thread{'s' if th > 1 else ''}", fns, f"lbs_v4_{th}",
              [("job", "bound skinning job (Player)"), ("linear_blend", "linear_blend() one call"),
               ("numpy", "NumPy fallback")], threads=th, per_thread=th > 1)
    scaled = M.copy()
    scaled[:, :, :3] *= np.random.default_rng(1).uniform(0.7, 1.4, (64, 1, 3)).astype(np.float32)
    n9 = np.ascontiguousarray(np.swapaxes(np.linalg.inv(scaled[:, :, :3].astype(np.float64)), 1, 2), np.float32)
    it = ext.lib.lbs_pos_nrm_it
    ptr = [ctypes.c_void_p(a.ctypes.data) for a in (mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], scaled, n9, opos, onrm)]
    job_it = kernels.skin_job(mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], scaled, apos, anrm)
    bench("skin 100k x 4, non-rigid palette (inverse transpose)",
          {"lbs_pos_nrm_it": lambda: it(n, *ptr, 1), "job": lambda: job_it.run(1)}, "lbs_pos_nrm_it",
          [("job", "bound skinning job")])
    scratch = np.zeros((64, 8), np.float32)
    job_dq = kernels.skin_job(mesh["pos"], mesh["nrm"], mesh["jidx"], mesh["w"], M, apos, anrm, "dqs")
    fns = {"dqs": lib.bind_dqs(mesh, M, scratch, opos, onrm, threads=1), "job": lambda: job_dq.run(1)}
    if numpy_too:
        fns["numpy"] = lambda: dual_quaternion(mesh["pos"], mesh["jidx"], mesh["w"], pal44, mesh["nrm"], backend="numpy")
    bench("dual-quaternion skin 100k x 4", fns, "dqs", [("job", "bound DQS job"), ("numpy", "NumPy fallback")])

    # ---- frame lerp
    v = 10_000
    frames = np.random.default_rng(2).normal(size=(2, v, 3)).astype(np.float32)
    out = np.zeros((v, 3), np.float32)
    copy = ext.lib.copy_f32
    src, dst = ctypes.c_void_p(frames[0].ctypes.data), ctypes.c_void_p(out.ctypes.data)
    fns = {"copy_f32": lambda: copy(v * 3, src, dst), "frame_lerp": lambda: frame_lerp(frames, 0, 1, 0.4, out=out)}
    if numpy_too:
        fns["numpy"] = lambda: frame_lerp(frames, 0, 1, 0.4, out=out, backend="numpy")
    bench("frame lerp 10k vertices (vs a copy of the output's bytes)", fns, "copy_f32",
          [("frame_lerp", "frame_lerp(out=)"), ("numpy", "NumPy fallback")])

    # ---- BCN
    bcn_path = next(corpus().rglob("BCN_Epileptic.X"), None)
    if bcn_path is not None:
        bcn = animkit.load(bcn_path)
        bp = Player(bcn)
        nv = sum(m.num_vertices for m in bcn.meshes)
        bmesh = cref.make_mesh(nv)
        bo, bn = np.zeros((nv, 3), np.float32), np.zeros((nv, 3), np.float32)
        c_lbs = lib.bind_lbs(bmesh, M, bo, bn, threads=1, fn="lbs_v4")
        span = max(bp.animation.duration if bp.animation is not None else 0.0, 1e-3)
        bt = [0.5 * span]

        def btick() -> float:  # BCN's clip time a game frame later
            bt[0] = (bt[0] + 1 / 60) % span
            return bt[0]

        def c_both() -> None:
            tick()
            c_one()
            c_lbs()

        fns = {"C pose + lbs_v4": c_both, "player": lambda: bp.evaluate(btick()),
               "evaluate": lambda: animkit.evaluate(bcn, None, btick())}
        if numpy_too:
            bslow = Player(bcn, backend="numpy")
            fns["numpy"] = lambda: bslow.evaluate(btick())
        bench(f"BCN_Epileptic.X evaluate ({nv} vertices)", fns, "C pose + lbs_v4",
              [("player", "Player.evaluate"), ("evaluate", "animkit.evaluate (cached Player, copied Frame)"),
               ("numpy", "NumPy fallback Player")])

    # ---- demo: explicit vs skeletal, and the cost of a long vertex animation
    from animkit.demo.character import build_character
    from animkit.ops.bake import bake

    demo = build_character()
    walk = demo.animation("walk")
    baked = bake(demo, walk, fps=30.0)
    sk, ex = Player(demo, walk), Player(baked)
    t = 0.5 * walk.duration + 0.013  # between two frames: two frames in play
    stats = interleaved({"skeletal": lambda: sk.evaluate(t), "explicit": lambda: ex.evaluate(t)},
                        rounds=rounds, per_round_time=per)
    results["demo"] = keep(stats)
    rows.append(["demo walk: explicit (baked, frame lerp) vs skeletal, positions + normals", "", "", "", ""])
    rows.extend(rows_for(stats, "skeletal", [("explicit", "explicit Player.evaluate")]))
    rows[-2][0] = "  skeletal Player.evaluate (reference)"
    short, long = bake(demo, walk, fps=300.0 / walk.duration), bake(demo, walk, fps=3000.0 / walk.duration)
    ps, pl = Player(short), Player(long)
    stats = interleaved({"300": lambda: ps.evaluate(t), "3000": lambda: pl.evaluate(t)}, rounds=rounds, per_round_time=per)
    results["baked_frames"] = keep(stats)
    rows.append([f"baked vertex animation: {long.meshes[0].num_morph_targets} vs "
                 f"{short.meshes[0].num_morph_targets} frames (O(1) in F)", "", "", "", ""])
    rows.extend(rows_for(stats, "300", [("3000", "3,000 frames")]))
    rows[-2][0] = "  300 frames (reference)"
    return rows, absolute, results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds")
    ap.add_argument("--no-numpy", action="store_true", help="skip the NumPy fallback rows")
    args = ap.parse_args()
    if not kernels.available():
        print("animkit._native is not built: every animkit row is the NumPy fallback", file=sys.stderr)
    t0 = cpu_ticks()
    rows, absolute, results = run(args.quick, not args.no_numpy)
    t1 = cpu_ticks()
    if t0 is not None and t1 is not None and t1[0] > t0[0]:
        results["steal_fraction"] = (t1[1] - t0[1]) / (t1[0] - t0[0])
        print(f"steal (host time taken from this virtual machine's CPUs) during the run: {100 * results['steal_fraction']:.1f} %")
    print(f"threads available: {os.cpu_count()}; OpenMP in animkit's build: {kernels.openmp()}; "
          f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(table(rows))
    if len(absolute) > 1:
        print("\nThe crowd in milliseconds.  On a loaded machine the wall time holds the other jobs' turns; the busiest "
              "thread's CPU time (scheduler clocks, /proc/self/task/*/schedstat) is what the call costs when each of "
              "its threads has a core:")
        print(table(absolute))
    print("wrote", write_json("runtime", {"ns": results}))


if __name__ == "__main__":
    main()
