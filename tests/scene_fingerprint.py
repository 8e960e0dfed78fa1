"""A Scene flattened to named fields, and a compact fingerprint of those fields, to tell two loads apart.

``flatten(scene)``: every field (nodes, meshes with decoded morph targets, skins, materials, every animation
sampler and channel, extras, the source report) as ``{"scene.nodes[3].rotation": array, ...}``.
``fingerprint(flat)``: per field its type and shape and, for numbers, the sum, the sum of magnitudes and a
position-weighted sum (weights 1..7 by index, so that a permutation shows); strings and small values as they
are.  ``fingerprint_differences(old, new, atol)``: what differs, floats within ``atol`` an element (the sums
within ``atol`` times their weights).  Used by tests/io/collada/test_collada_same_scenes.py (the reader's
loads of the corpus against those of the version before its speed work) and benchmarks/compare_loads.py.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np


def _plain(value: Any, prefix: str, out: dict[str, Any]) -> None:
    if hasattr(value, "__dataclass_fields__"):
        for name in value.__dataclass_fields__:
            if name != "runtime_cache":
                _plain(getattr(value, name), f"{prefix}.{name}", out)
    elif isinstance(value, dict):
        out[f"{prefix}#keys"] = sorted(map(str, value))
        for k, v in value.items():
            _plain(v, f"{prefix}[{k}]", out)
    elif isinstance(value, (list, tuple)):
        out[f"{prefix}#len"] = len(value)
        for k, v in enumerate(value):
            _plain(v, f"{prefix}[{k}]", out)
    elif isinstance(value, np.ndarray):
        out[prefix] = np.array(value)
    else:
        out[prefix] = value


def flatten(scene: Any) -> dict[str, Any]:
    """Every field of a Scene (morph targets decoded) as a flat {name: leaf} dict."""
    out: dict[str, Any] = {}
    for k, mesh in enumerate(scene.meshes):
        out[f"meshes[{k}].morph_targets"] = None if mesh.morph_targets is None else np.array(mesh.morph_targets)
        out[f"meshes[{k}].morph_normals"] = None if mesh.morph_normals is None else np.array(mesh.morph_normals)
    _plain(scene, "scene", out)
    return out


def _weights(n: int) -> np.ndarray:
    return (np.arange(n) % 7 + 1).astype(np.float64)


def fingerprint(flat: dict[str, Any]) -> dict[str, Any]:
    """JSON-ready summary of ``flatten``'s fields."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        if isinstance(value, np.ndarray):
            kind = value.dtype.kind
            if kind in "fiub":
                x = value.astype(np.float64).reshape(-1)
                out[key] = ["array", kind, list(value.shape), float(x.sum()), float(np.abs(x).sum()),
                            float(x @ _weights(x.shape[0]))]
            else:
                out[key] = ["array", kind, list(value.shape), repr(value.tolist())[:200]]
        elif isinstance(value, str) and os.path.isabs(value):
            out[key] = ["path", os.path.basename(value)]  # the file and its textures: where the corpus lies varies
        elif isinstance(value, (bool, int, float, str)) or value is None:
            out[key] = value
        elif isinstance(value, bytes):
            out[key] = ["bytes", len(value), sum(value)]
        else:
            out[key] = repr(value)[:200]
    return out


def dumps(prints: dict[str, dict[str, Any]]) -> str:
    """Fingerprints of several files as JSON, one field a line."""
    files = [f"{json.dumps(name)}: {{\n" + ",\n".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in sorted(fp.items()))
             + "\n}" for name, fp in sorted(prints.items())]
    return "{\n" + ",\n".join(files) + "\n}\n"


def fingerprint_differences(old: dict[str, Any], new: dict[str, Any], atol: float = 1e-6) -> list[str]:
    """What differs between two fingerprints (numbers within ``atol`` an element)."""
    found = [f"{k}: only in the first" for k in sorted(old.keys() - new.keys())]
    found += [f"{k}: only in the second" for k in sorted(new.keys() - old.keys())]
    for key in sorted(old.keys() & new.keys()):
        a, b = old[key], new[key]
        if isinstance(a, list) and len(a) == 6 and a[0] == "array" and isinstance(b, list) and len(b) == 6:
            n = int(np.prod(a[2]))
            bounds = (atol * n, atol * n, atol * float(_weights(n).sum()))
            if a[:3] != b[:3] or any(abs(x - y) > tol + 1e-12 * abs(x) for x, y, tol in zip(a[3:], b[3:], bounds,
                                                                                            strict=True)):
                found.append(f"{key}: {a} vs {b}")
        elif isinstance(a, float) and isinstance(b, float):
            if not abs(a - b) <= atol:
                found.append(f"{key}: {a!r} vs {b!r}")
        elif a != b:
            found.append(f"{key}: {a!r} vs {b!r}")
    return found


def assert_loads_as_printed(prints: dict[str, Any], name: str, root: Any, atol: float = 1e-6) -> None:
    """``animkit.load(root / name)`` has the fingerprint ``prints[name]`` (warnings ignored; skipped when the
    corpus lacks the file), or raises as it says: ``{"error": "FormatError: {path}, byte 0: ..."}``
    (``{path}`` standing for the file's path)."""
    import warnings

    import pytest

    import animkit

    path = root / name
    if not path.is_file():
        pytest.skip(f"{name} is not in the corpus")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if "error" in prints[name]:
            with pytest.raises(Exception) as raised:
                animkit.load(path)
            assert f"{raised.type.__name__}: {raised.value}" == prints[name]["error"].replace("{path}", str(path))
            return
        scene = animkit.load(path)
    assert fingerprint_differences(prints[name], fingerprint(flatten(scene)), atol=atol) == []


def same_scenes_test(prints_file: Any, atol: float) -> Any:
    """The test that every corpus file named in ``prints_file`` (a JSON of fingerprints beside the test module,
    written by ``benchmarks/compare_loads.py --write-fingerprints``) loads to its fingerprint within ``atol``
    (``assert_loads_as_printed``), parametrised by file name; a test module binds it to a ``test_`` name."""
    import pytest

    from helpers import corpus_dir

    prints = json.loads(prints_file.read_text())

    @pytest.mark.parametrize("name", sorted(prints))
    def test(name: str) -> None:
        assert_loads_as_printed(prints, name, corpus_dir(), atol=atol)

    return test
