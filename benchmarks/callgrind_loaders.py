"""Instructions of one in-process ``animkit.load`` beside Assimp's import, counted by callgrind.

    python benchmarks/callgrind_loaders.py FILE [FILE ...] [--loads 3] [--src SRC ...]
    python benchmarks/callgrind_loaders.py --preset fbx-collada-md5 --src src /tmp/old/src

Timing on a shared machine moves with its load; instruction counts do not.  animkit: a Python
process that imports animkit and loads the file once (warm-up), run with ``--loads`` more loads
and with none; the difference over ``--loads`` is one load.  Assimp: ``assimp info FILE -r``
less the same command on the 5 KB cube (its start-up), as in bench_loaders.py.  Files are
relative to the corpus folder or absolute, or a ``--preset`` (``PRESETS``: the biggest files of a
format family); each ``--src`` tree (this checkout's by default; another commit's exported with ``git
archive``) gets its own column.  Slow (valgrind runs Python about 50x slower).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import SRC, corpus, table
from bench_loaders import TINY

COLLECTED = re.compile(r"Collected : (\d+)")
PRESETS = {
    "fbx-collada-md5": ["assimp/FBX/animation_with_skeleton.fbx",
                        "assimp/FBX/nonbsd/2013_BINARY/multiple_animations_test.fbx",
                        "assimp/FBX/nonbsd/2013_BINARY/duck.fbx", "assimp/FBX/nonbsd/2013_ASCII/jeep1.fbx",
                        "assimp/Collada/COLLADA.dae", "assimp/Collada/duck.dae",
                        "assimp/Collada/library_animation_clips.dae", "assimp/MD5/nonbsd/Bob.md5mesh"],
}
"""Named file lists: the biggest corpus files of each format (and the FBX whose cubic keys are resampled)."""
_SCRIPT = r"""
import sys, warnings
sys.path.insert(0, sys.argv[1])
import animkit
warnings.simplefilter("ignore")
for _ in range(1 + int(sys.argv[3])):
    animkit.load(sys.argv[2])
"""


def instructions(command: list[str]) -> int:
    """Instructions callgrind counts for ``command`` (its children not followed)."""
    # one thread for NumPy's BLAS and OpenMP: callgrind counts every thread, and an idle BLAS helper thread's spin
    # moved a load's count by 0.5-3M between runs
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/out", *command],
                              capture_output=True, text=True, check=False, env=env)
    found = COLLECTED.search(done.stderr)
    if found is None:
        raise RuntimeError(f"callgrind counted nothing for {command}: {done.stderr[-400:]}")
    return int(found.group(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*")
    ap.add_argument("--preset", choices=sorted(PRESETS), help="a named list of files (added to FILES)")
    ap.add_argument("--loads", type=int, default=3)
    ap.add_argument("--src", nargs="+", default=[str(SRC)], help="the animkit source trees to count")
    args = ap.parse_args()
    files = [*args.files, *PRESETS.get(args.preset or "", [])]
    if not files:
        ap.error("give FILES or --preset")
    root = corpus()
    assimp = shutil.which("assimp")
    startup = instructions([assimp, "info", str(root / TINY), "-r"]) if assimp else None
    many = len(args.src) > 1
    head = ["file"]
    for src in args.src:
        tag = f" [{src}]" if many else ""
        head += [f"animkit M instr. / load{tag}", f"animkit / assimp adj.{tag}"]
    rows = [head + ["assimp M instr. (adj.)"]]
    for name in files:
        path = Path(name) if Path(name).is_absolute() else root / name
        theirs = None if startup is None else instructions([assimp, "info", str(path), "-r"]) - startup
        row = [name]
        for src in args.src:
            base = [sys.executable, "-c", _SCRIPT, src, str(path)]
            mine = (instructions([*base, str(args.loads)]) - instructions([*base, "0"])) / args.loads
            row += [f"{mine / 1e6:.1f}", "-" if not theirs else f"{mine / theirs:.2f}"]
        rows.append(row + ["-" if theirs is None else f"{theirs / 1e6:.1f}"])
        print("  ".join(rows[-1]), file=sys.stderr, flush=True)  # progress: valgrind is slow
    print(table(rows))


if __name__ == "__main__":
    main()
