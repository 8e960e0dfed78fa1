"""Instructions of one in-process ``animkit.load`` beside Assimp's import, counted by callgrind.

    python benchmarks/callgrind_loaders.py FILE [FILE ...] [--loads 3]

Timing on a shared machine moves with its load; instruction counts do not.  animkit: a Python
process that imports animkit and loads the file once (warm-up), run with ``--loads`` more loads
and with none; the difference over ``--loads`` is one load.  Assimp: ``assimp info FILE -r``
less the same command on the 5 KB cube (its start-up), as in bench_loaders.py.  Files are
relative to the corpus folder or absolute.  Slow (valgrind runs Python about 50x slower).
"""

from __future__ import annotations

import argparse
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
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/out", *command],
                              capture_output=True, text=True, check=False)
    found = COLLECTED.search(done.stderr)
    if found is None:
        raise RuntimeError(f"callgrind counted nothing for {command}: {done.stderr[-400:]}")
    return int(found.group(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--loads", type=int, default=3)
    ap.add_argument("--src", default=str(SRC), help="the animkit source tree to count")
    args = ap.parse_args()
    root = corpus()
    assimp = shutil.which("assimp")
    startup = instructions([assimp, "info", str(root / TINY), "-r"]) if assimp else None
    rows = [["file", "animkit M instr. / load", "assimp M instr. (adj.)", "animkit / assimp adj."]]
    for name in args.files:
        path = Path(name) if Path(name).is_absolute() else root / name
        base = [sys.executable, "-c", _SCRIPT, args.src, str(path)]
        mine = (instructions([*base, str(args.loads)]) - instructions([*base, "0"])) / args.loads
        theirs = None if startup is None else instructions([assimp, "info", str(path), "-r"]) - startup
        rows.append([name, f"{mine / 1e6:.1f}", "-" if theirs is None else f"{theirs / 1e6:.1f}",
                     "-" if not theirs else f"{mine / theirs:.2f}"])
    print(table(rows))


if __name__ == "__main__":
    main()
