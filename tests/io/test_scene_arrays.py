"""Every array a loader puts in a Scene (meshes, nodes, skins, animation samplers, materials) is C-contiguous, on
every corpus file a registered format reads: the renderer hands them to OpenGL buffers and the compiled kernels read
them as flat C arrays.  (A loader that makes its objects past ``__init__``, as ``model.instances`` does, must store
them so itself: MD2's triangle indices once came out of a column gather in Fortran order, and moderngl refused them.)"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

import animkit
from animkit.errors import AnimkitError
from animkit.io import registry
from helpers import corpus_dir


def _arrays(obj: object, where: str):
    """(where, array) of every ndarray field of a dataclass object."""
    if not dataclasses.is_dataclass(obj):
        return
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name, None)
        if isinstance(value, np.ndarray):
            yield f"{where}.{f.name}", value


def test_every_loaded_array_is_c_contiguous() -> None:
    root = corpus_dir()
    known = {e for fmt in registry.formats().values() for e in fmt.extensions}
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in known
                   and "oracle" not in p.parts and p.stat().st_size <= 4 << 20)
    loaded, bad = 0, []
    for path in files:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # what a load drops or converts is reported, not under test here
                scene = animkit.load(path)
        except (AnimkitError, OSError):
            continue  # a corpus file made to be refused, or one needing its neighbours
        loaded += 1
        groups = [("mesh", scene.meshes), ("node", scene.nodes), ("skin", scene.skins),
                  ("material", scene.materials), ("animation", scene.animations)]
        for kind, objs in groups:
            for i, obj in enumerate(objs):
                items = list(_arrays(obj, f"{kind}[{i}]"))
                for j, sampler in enumerate(getattr(obj, "samplers", [])):
                    items += list(_arrays(sampler, f"{kind}[{i}].samplers[{j}]"))
                bad += [f"{path.relative_to(root)}: {w} {a.shape}" for w, a in items if not a.flags.c_contiguous]
    assert loaded > 80, loaded
    assert not bad, bad[:20]
