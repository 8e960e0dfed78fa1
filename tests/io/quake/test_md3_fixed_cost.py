"""Pieces of the .md3 reader's fixed-cost work (issue 10) against what they replaced: the records copied as bytes
against ``ndarray.copy``, and the tree root's kept walk against the walk itself."""

from __future__ import annotations

import os

import numpy as np
import pytest

from animkit.io.quake import md3, skins


@pytest.mark.parametrize("dtype", [md3.FRAME, md3.TAG])
@pytest.mark.parametrize("count", [0, 1, 37])
def test_records_copied_as_bytes_are_what_copy_gives(dtype: np.dtype, count: int):
    rng = np.random.default_rng(count)
    raw = rng.integers(0, 256, size=3 + count * dtype.itemsize, dtype=np.uint8).tobytes()  # NaN payloads and all
    view = np.frombuffer(raw, dtype=dtype, count=count, offset=3)  # unaligned, read-only, as parse reads them
    got, want = md3._copied(view), view.copy()
    assert got.dtype == want.dtype and got.shape == want.shape and got.tobytes() == want.tobytes()
    assert got.flags.writeable and got.flags.c_contiguous and not np.shares_memory(got, view)


def _walk(folder: str) -> str:
    here = folder
    while True:
        up, leaf = os.path.split(here)
        if leaf.lower() == "models":
            return up
        if up == here:
            return folder
        here = up


@pytest.mark.parametrize("rel", ["baseq3/models/players/x", "baseq3/MODELS/a/models/b", "plain/folder", "models"])
def test_tree_root_is_the_walk_up_to_models(tmp_path, rel: str):
    folder = tmp_path / rel
    folder.mkdir(parents=True)
    model = folder / "m.md3"
    model.write_bytes(b"")
    real = os.path.realpath(folder)
    assert str(skins.tree_root(model)) == _walk(real) == str(skins.tree_root(folder))
    assert str(skins.tree_root(model)) == _walk(real)  # the kept walk, asked again


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_a_texture_coordinate_that_is_not_finite_is_named_at_its_block(monkeypatch, compiled: bool, bad: float):
    import importlib

    from animkit.io.binary import read_file
    from helpers import corpus_dir

    validate = importlib.import_module("animkit.scene.validate")  # the module (the package exports a function so named)

    path = corpus_dir() / "assimp" / "MD3" / "nonbsd" / "watercan.md3"
    if not path.is_file():
        pytest.skip("watercan.md3 is not in the corpus")
    data = bytearray(read_file(path))
    surface = md3.parse_header(bytes(data))["ofs_surfaces"]
    ofs_st = int(np.frombuffer(bytes(data), "<i4", 1, surface + 96)[0])
    np.frombuffer(data, "<f4", 2, surface + ofs_st + 8 * 5)[1:] = bad  # vertex 5's v
    monkeypatch.setattr(validate, "COMPILED", compiled and validate.COMPILED)
    with pytest.raises(md3.FormatError, match="surface texture coordinates are not finite") as info:
        md3.parse(bytes(data), path)
    assert info.value.offset == surface + ofs_st
