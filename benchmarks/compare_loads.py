"""The Scenes two animkit source trees load from the same files, compared field by field.

    python benchmarks/compare_loads.py --old /tmp/old/src [--new src] [--ext .dae .zae] [--atol 1e-6] [FILE ...]

A speed change to a reader must not change what it reads.  Each tree loads every corpus file with one of
``--ext`` (or the FILEs) in a process of its own; every Scene is flattened to named arrays and values
(``tests/scene_fingerprint.flatten``: node names, parents, T R S, mesh positions / indices / normals / uvs / colours / joints /
weights / morph targets, skins, materials, every animation sampler and channel, extras, the source
report) and the two are compared: strings, ints and shapes exactly, floats within ``--atol``.  Prints one
line per file and every difference; exits 1 when any file differs.  ``--write-fingerprints JSON`` also writes
the old tree's fingerprints of the files (what tests/io/collada/test_collada_same_scenes.py checks against).
"""

from __future__ import annotations

import argparse
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from _common import SRC, corpus
from scene_fingerprint import dumps, fingerprint

_WORKER = r"""
import pickle, sys, warnings
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, sys.argv[2])
import animkit
from scene_fingerprint import flatten
warnings.simplefilter("ignore")
out = {}
for path in sys.argv[4:]:
    try:
        out[path] = flatten(animkit.load(path))
    except Exception as exc:
        out[path] = {"error": type(exc).__name__ + ": " + str(exc)}
with open(sys.argv[3], "wb") as fh:
    pickle.dump(out, fh)
"""


def differences(old: dict[str, Any], new: dict[str, Any], atol: float) -> list[str]:
    """What differs between two flattened Scenes (floats within ``atol``)."""
    found = [f"{k}: only in the old" for k in old.keys() - new.keys()]
    found += [f"{k}: only in the new" for k in new.keys() - old.keys()]
    for k in sorted(old.keys() & new.keys()):
        a, b = old[k], new[k]
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            a, b = np.asarray(a), np.asarray(b)
            if a.shape != b.shape or a.dtype.kind != b.dtype.kind or (a.dtype.kind in "fc" and a.dtype != b.dtype):
                found.append(f"{k}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}")
            elif a.dtype.kind in "fc":
                if not np.allclose(a, b, rtol=0.0, atol=atol, equal_nan=True):
                    found.append(f"{k}: largest difference {np.nanmax(np.abs(a - b)):.3g}")
            elif not np.array_equal(a, b):
                found.append(f"{k}: values differ")
        elif isinstance(a, float) and isinstance(b, float):
            if not abs(a - b) <= atol:
                found.append(f"{k}: {a!r} vs {b!r}")
        elif type(a) is not type(b) or a != b:
            found.append(f"{k}: {a!r} vs {b!r}")
    return found


def load_all(src: Path, files: list[Path]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "scenes.pickle"
        subprocess.run([sys.executable, "-c", _WORKER, str(src), str(Path(__file__).resolve().parent.parent / "tests"),
                        str(out),
                        *map(str, files)], check=True)
        with out.open("rb") as fh:
            loaded: dict[str, Any] = pickle.load(fh)
    return loaded


def shown(f: Path) -> Path:
    """A file's path relative to the corpus folder, or as given when it lies outside it."""
    full, root = f.resolve(), corpus().resolve()
    return full.relative_to(root) if full.is_relative_to(root) else f


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--old", type=Path, required=True, help="the animkit src tree of the old version")
    ap.add_argument("--new", type=Path, default=SRC, help="the animkit src tree of the new version (this checkout's)")
    ap.add_argument("--ext", nargs="*", default=[".dae", ".zae"], help="corpus files with these extensions")
    ap.add_argument("--atol", type=float, default=1e-6)
    ap.add_argument("--write-fingerprints", type=Path, metavar="JSON",
                    help="also write the old tree's fingerprints (tests/scene_fingerprint.py) of the files there")
    args = ap.parse_args()
    files = args.files or sorted(p for p in corpus().rglob("*") if p.suffix.lower() in args.ext and p.is_file())
    old, new = load_all(args.old, files), load_all(args.new, files)
    if args.write_fingerprints:  # keyed by the path in the corpus, or as given for a file outside it
        prints = {shown(f).as_posix(): fingerprint(old[str(f)]) for f in files}
        args.write_fingerprints.write_text(dumps(prints))
    failed = 0
    for f in files:
        diff = differences(old[str(f)], new[str(f)], args.atol)
        print(f"{'same' if not diff else 'DIFFERS'}  {shown(f)}"
              f"  ({len(new[str(f)])} fields)")
        for d in diff[:20]:
            print("    " + d)
        failed += bool(diff)
    print(f"{len(files) - failed} of {len(files)} files load the same")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
