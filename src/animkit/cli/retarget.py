"""``animkit retarget``: a mocap clip played on another character, written as .glb."""

from __future__ import annotations

import argparse
from pathlib import Path

from animkit.cli.common import UsageError, arguments, command, finite_float


def _retarget_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="MOCAP", help="the motion: a .bvh file (or any model with a clip)")
    p.add_argument("paths", nargs="+", metavar="TARGET OUT", help="the character model and the output .glb "
                   "(with --demo: OUT only)")
    p.add_argument("--demo", action="store_true", help="retarget onto the built-in demo character")
    p.add_argument("--map", help="JSON file {target joint: source joint} applied over the automatic humanoid map")
    p.add_argument("--fps", type=finite_float, help="resample at this rate (default: the mocap's own key times)")
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")


@command("retarget", "play a mocap clip on another character; writes the character with that clip as .glb")
@arguments(_retarget_args)
def cmd_retarget(args: argparse.Namespace) -> int:
    import animkit
    from animkit.io.atomic import atomic_file
    from animkit.ops.retarget import read_joint_map, retarget

    if len(args.paths) != (1 if args.demo else 2):
        raise UsageError("give MOCAP TARGET OUT, or MOCAP --demo OUT")
    out = Path(args.paths[-1])
    if out.suffix.lower() != ".glb":
        raise UsageError(f"{out}: OUT must end in .glb")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    if args.fps is not None and not args.fps > 0:
        raise UsageError(f"--fps must be positive, got {args.fps}")
    joint_map = read_joint_map(args.map) if args.map else None
    source = animkit.load(args.file)
    target = animkit.demo_character() if args.demo else animkit.load(args.paths[0])
    clip = retarget(source, None, target, joint_map, fps=args.fps)
    target.animations = [clip]
    with atomic_file(out, overwrite=args.force) as tmp:
        animkit.save(target, tmp)
    info = clip.extras["retarget"]
    print(f"wrote {out}: {clip.name!r}, {clip.duration:.2f} s, {clip.samplers[0].num_keys} keys, "
          f"{len(info['joint_map'])} joints mapped, root scale {info['scale']:.4g}")
    return 0
