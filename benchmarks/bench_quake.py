"""Quake .md2 / .md3 speed: load times, one evaluated frame of an assembled player, tag lerp error.

    python benchmarks/bench_quake.py [--corpus ../shared/corpus] [--out benchmarks/results/quake.json]

Reports (median and minimum of repeated runs, seconds):
- load of every corpus .md2 and of each OpenArena player (with the shotgun at tag_weapon);
- one frame of the largest player: ``evaluate`` with a reused PosePlan (the runtime case) and
  without (plan built per call), for LEGS_RUN + TORSO_ATTACK at a time between frames;
- how far the tag samplers are from Quake 3's R_LerpTag (normalised lerp of the axes) inside
  every animation.cfg clip, with keys at frames only and with the default densification.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import animkit
from _common import machine, timeit
from animkit.anim.pose import PosePlan
from animkit.io.quake import md3
from animkit.io.quake.player import parse_animation_cfg
from animkit.io.quake.tags import TAG_MAX_STEP_DEG, tag_lerp_deviation, tag_samplers


def median_time(fn: Any, repeat: int = 7) -> dict[str, float]:
    """Median and minimum seconds (benchmarks/_common.timeit; the minimum is the better estimate here)."""
    return timeit(fn, repeats=repeat, warmup=1)


def tag_lerp_error_deg(folder: Path, max_step_deg: float | None) -> dict[str, Any]:
    """Largest origin distance / angle between the tag samplers and R_LerpTag over every clip of a player."""
    cfg = parse_animation_cfg((folder / "animation.cfg").read_text("latin-1"))
    out: dict[str, Any] = {}
    for part in ("lower", "upper"):
        parsed = md3.read(folder / f"{part}.md3")
        for tag in parsed.tag_names:
            origins, axes = parsed.tag(tag)
            worst, keys = [0.0, 0.0], 0
            for entry in cfg.entries:
                if entry.part == "both" or (entry.part == "legs") == (part == "lower"):
                    clip = entry.clip()
                    trans, rot = tag_samplers(origins, axes, clip, "LINEAR", 1, max_step_deg)
                    keys += rot.num_keys
                    d = tag_lerp_deviation(origins, axes, clip, trans, rot)
                    worst = [max(worst[0], d[0]), max(worst[1], d[1])]
            out[f"{part}:{tag}"] = {"max_origin_units": round(worst[0], 7), "max_angle_deg": round(worst[1], 4),
                                    "rotation_keys": keys}
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = os.environ.get("ANIMKIT_CORPUS", str(Path(__file__).resolve().parents[2] / "shared" / "corpus"))
    parser.add_argument("--corpus", default=default)
    parser.add_argument("--out", default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    corpus = Path(args.corpus)
    players = corpus / "openarena" / "models" / "players"
    shotgun = corpus / "openarena" / "models" / "weapons2" / "shotgun" / "shotgun.md3"
    report: dict[str, Any] = {"machine": machine(), "md2_load_s": {}, "player_load_s": {}}
    for path in sorted((corpus / "assimp" / "MD2").rglob("*.md2")):
        report["md2_load_s"][path.name] = median_time(lambda p=path: animkit.load(p))
    sizes = {}
    for folder in sorted(p for p in players.iterdir() if p.is_dir()):
        sizes[folder.name] = sum(f.stat().st_size for f in folder.glob("*.md3") if "_" not in f.stem)
        report["player_load_s"][folder.name] = median_time(lambda f=folder: animkit.load(f, weapon=shotgun))
    largest = max(sizes, key=sizes.get)
    scene = animkit.load(players / largest, weapon=shotgun)
    anim = md3.player_animation(scene, "LEGS_RUN", "TORSO_ATTACK")
    plan = PosePlan(scene, anim)
    t = 0.123
    verts = sum(m.num_vertices for m in scene.meshes)
    report["largest_player"] = {"model": largest, "md3_bytes": sizes[largest], "render_vertices": verts,
                                "nodes": len(scene.nodes), "animations": len(scene.animations)}
    report["evaluate_frame_s"] = {
        "with_plan": median_time(lambda: animkit.evaluate(scene, anim, t, plan=plan), 51),
        "without_plan": median_time(lambda: animkit.evaluate(scene, anim, t), 21),
        "plan_build": median_time(lambda: PosePlan(scene, anim), 21),
    }
    report["tag_vs_R_LerpTag"] = {
        f"{m} ({'keys at frames only' if step is None else f'max step {step:g} deg'})": tag_lerp_error_deg(players / m, step)
        for m in sizes for step in (None, TAG_MAX_STEP_DEG)}
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
    return report


if __name__ == "__main__":
    main()
