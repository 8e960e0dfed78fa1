"""Pieces shared by the Quake 2 / Quake 3 readers (md2.py, md3.py, q3player.py).

* ``ANORMS``: the 162-entry Quake 2 normal table (``lightnormalindex`` -> unit vector);
  ``latlong_normals()``: Quake 3's 65,536 lat/long normals as one table;
* one-hot frame samplers (vertex animation as morph weights) and tag samplers;
* ``q3_lerp_tag`` (Quake 3's R_LerpTag) and the tag -> TRS conversion;
* ``.skin`` files, ``.shader`` scripts and texture resolution inside the model's tree;
* the memory comparison the study asks for (file frames / float32 frames / skeleton).

The normal table is transcribed from assimp/assimp ``code/AssetLib/MD2/MD2NormalTable.h`` (BSD-3-Clause,
Copyright (c) 2006-2025 assimp team; described there as a slightly modified copy of
id Software's ``client/anorms.h`` from the Quake 2 source, whose values it matches).
The order is arbitrary, so the table cannot be computed; do not edit the numbers.
Checks (formats.md 3.3) are in tests/test_md2.py.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import FormatError
from animkit.io.binary import read_array
from animkit.io.paths import resolve_inside
from animkit.scene.model import Animation, Material, Sampler
from animkit.scene.transforms import matrix3_to_quat

_TABLE = """
-0.525731  0.000000  0.850651
-0.442863  0.238856  0.864188
-0.295242  0.000000  0.955423
-0.309017  0.500000  0.809017
-0.162460  0.262866  0.951056
 0.000000  0.000000  1.000000
 0.000000  0.850651  0.525731
-0.147621  0.716567  0.681718
 0.147621  0.716567  0.681718
 0.000000  0.525731  0.850651
 0.309017  0.500000  0.809017
 0.525731  0.000000  0.850651
 0.295242  0.000000  0.955423
 0.442863  0.238856  0.864188
 0.162460  0.262866  0.951056
-0.681718  0.147621  0.716567
-0.809017  0.309017  0.500000
-0.587785  0.425325  0.688191
-0.850651  0.525731  0.000000
-0.864188  0.442863  0.238856
-0.716567  0.681718  0.147621
-0.688191  0.587785  0.425325
-0.500000  0.809017  0.309017
-0.238856  0.864188  0.442863
-0.425325  0.688191  0.587785
-0.716567  0.681718 -0.147621
-0.500000  0.809017 -0.309017
-0.525731  0.850651  0.000000
 0.000000  0.850651 -0.525731
-0.238856  0.864188 -0.442863
 0.000000  0.955423 -0.295242
-0.262866  0.951056 -0.162460
 0.000000  1.000000  0.000000
 0.000000  0.955423  0.295242
-0.262866  0.951056  0.162460
 0.238856  0.864188  0.442863
 0.262866  0.951056  0.162460
 0.500000  0.809017  0.309017
 0.238856  0.864188 -0.442863
 0.262866  0.951056 -0.162460
 0.500000  0.809017 -0.309017
 0.850651  0.525731  0.000000
 0.716567  0.681718  0.147621
 0.716567  0.681718 -0.147621
 0.525731  0.850651  0.000000
 0.425325  0.688191  0.587785
 0.864188  0.442863  0.238856
 0.688191  0.587785  0.425325
 0.809017  0.309017  0.500000
 0.681718  0.147621  0.716567
 0.587785  0.425325  0.688191
 0.955423  0.295242  0.000000
 1.000000  0.000000  0.000000
 0.951056  0.162460  0.262866
 0.850651 -0.525731  0.000000
 0.955423 -0.295242  0.000000
 0.864188 -0.442863  0.238856
 0.951056 -0.162460  0.262866
 0.809017 -0.309017  0.500000
 0.681718 -0.147621  0.716567
 0.850651  0.000000  0.525731
 0.864188  0.442863 -0.238856
 0.809017  0.309017 -0.500000
 0.951056  0.162460 -0.262866
 0.525731  0.000000 -0.850651
 0.681718  0.147621 -0.716567
 0.681718 -0.147621 -0.716567
 0.850651  0.000000 -0.525731
 0.809017 -0.309017 -0.500000
 0.864188 -0.442863 -0.238856
 0.951056 -0.162460 -0.262866
 0.147621  0.716567 -0.681718
 0.309017  0.500000 -0.809017
 0.425325  0.688191 -0.587785
 0.442863  0.238856 -0.864188
 0.587785  0.425325 -0.688191
 0.688191  0.587785 -0.425325
-0.147621  0.716567 -0.681718
-0.309017  0.500000 -0.809017
 0.000000  0.525731 -0.850651
-0.525731  0.000000 -0.850651
-0.442863  0.238856 -0.864188
-0.295242  0.000000 -0.955423
-0.162460  0.262866 -0.951056
 0.000000  0.000000 -1.000000
 0.295242  0.000000 -0.955423
 0.162460  0.262866 -0.951056
-0.442863 -0.238856 -0.864188
-0.309017 -0.500000 -0.809017
-0.162460 -0.262866 -0.951056
 0.000000 -0.850651 -0.525731
-0.147621 -0.716567 -0.681718
 0.147621 -0.716567 -0.681718
 0.000000 -0.525731 -0.850651
 0.309017 -0.500000 -0.809017
 0.442863 -0.238856 -0.864188
 0.162460 -0.262866 -0.951056
 0.238856 -0.864188 -0.442863
 0.500000 -0.809017 -0.309017
 0.425325 -0.688191 -0.587785
 0.716567 -0.681718 -0.147621
 0.688191 -0.587785 -0.425325
 0.587785 -0.425325 -0.688191
 0.000000 -0.955423 -0.295242
 0.000000 -1.000000  0.000000
 0.262866 -0.951056 -0.162460
 0.000000 -0.850651  0.525731
 0.000000 -0.955423  0.295242
 0.238856 -0.864188  0.442863
 0.262866 -0.951056  0.162460
 0.500000 -0.809017  0.309017
 0.716567 -0.681718  0.147621
 0.525731 -0.850651  0.000000
-0.238856 -0.864188 -0.442863
-0.500000 -0.809017 -0.309017
-0.262866 -0.951056 -0.162460
-0.850651 -0.525731  0.000000
-0.716567 -0.681718 -0.147621
-0.716567 -0.681718  0.147621
-0.525731 -0.850651  0.000000
-0.500000 -0.809017  0.309017
-0.238856 -0.864188  0.442863
-0.262866 -0.951056  0.162460
-0.864188 -0.442863  0.238856
-0.809017 -0.309017  0.500000
-0.688191 -0.587785  0.425325
-0.681718 -0.147621  0.716567
-0.442863 -0.238856  0.864188
-0.587785 -0.425325  0.688191
-0.309017 -0.500000  0.809017
-0.147621 -0.716567  0.681718
-0.425325 -0.688191  0.587785
-0.162460 -0.262866  0.951056
 0.442863 -0.238856  0.864188
 0.162460 -0.262866  0.951056
 0.309017 -0.500000  0.809017
 0.147621 -0.716567  0.681718
 0.000000 -0.525731  0.850651
 0.425325 -0.688191  0.587785
 0.587785 -0.425325  0.688191
 0.688191 -0.587785  0.425325
-0.955423  0.295242  0.000000
-0.951056  0.162460  0.262866
-1.000000  0.000000  0.000000
-0.850651  0.000000  0.525731
-0.955423 -0.295242  0.000000
-0.951056 -0.162460  0.262866
-0.864188  0.442863 -0.238856
-0.951056  0.162460 -0.262866
-0.809017  0.309017 -0.500000
-0.864188 -0.442863 -0.238856
-0.951056 -0.162460 -0.262866
-0.809017 -0.309017 -0.500000
-0.681718  0.147621 -0.716567
-0.681718 -0.147621 -0.716567
-0.850651  0.000000 -0.525731
-0.688191  0.587785 -0.425325
-0.587785  0.425325 -0.688191
-0.425325  0.688191 -0.587785
-0.425325 -0.688191 -0.587785
-0.587785 -0.425325 -0.688191
-0.688191 -0.587785 -0.425325
"""

#: (162, 3) float64 unit normals indexed by an MD2 vertex's ``lightnormalindex``.
ANORMS: np.ndarray = np.array(_TABLE.split(), dtype=np.float64).reshape(162, 3)
ANORMS.setflags(write=False)
#: (256, 3) float32 normals for any byte: ANORMS, then indices past 161 clamped to 161 (one gather decodes a frame).
ANORMS_BYTE: np.ndarray = ANORMS[np.minimum(np.arange(256), 161)].astype(np.float32)
ANORMS_BYTE.setflags(write=False)



@lru_cache(maxsize=1)
def latlong_normals() -> np.ndarray:
    """(65536, 3) float32 unit normal of every MD3 lat/long code (read-only; built once, 0.8 MB).

    Code ``n``: lat = (n >> 8) and lng = (n & 255), in 256ths of a turn; the
    normal is (cos lat sin lng, sin lat sin lng, cos lng), computed in float64
    and rounded once to float32 (tr_surface.c's decode, exactly as per-vertex
    trigonometry gives it).  A file's normals are then one gather.
    """
    angle = np.arange(256, dtype=np.float64) * (2.0 * np.pi / 256.0)
    cos, sin = np.cos(angle), np.sin(angle)
    table = np.empty((256, 256, 3), np.float32)  # [lat, lng]
    table[..., 0] = cos[:, None] * sin[None, :]
    table[..., 1] = sin[:, None] * sin[None, :]
    table[..., 2] = cos[None, :]
    table = table.reshape(65536, 3)
    table.setflags(write=False)
    return table


# -- conventions ---------------------------------------------------------------------------------

#: xyzw root rotation from Quake's model space (Z up, facing +X, left +Y) to glTF's
#: convention (Y up, facing +Z, left +X): -90 degrees about X (assimp's root turn, y' = z),
#: then -90 degrees about Y so the character faces +Z like every glTF asset.
QUAKE_TO_GLTF = np.array([-0.5, -0.5, -0.5, 0.5])

#: image extensions tried, in order, when a texture name's own file is missing (ioq3 R_FindImageFile).
IMAGE_EXTENSIONS = (".tga", ".jpg", ".jpeg", ".png", ".pcx", ".bmp")

#: joints assumed for the "same motion as a skeleton" figure of the memory comparison.
SKELETON_JOINTS = 20


@dataclass(frozen=True)
class Clip:
    """A named run of model frames played at a fixed rate.

    first : first model frame; count : frames (> 0); loop : frames at the end that
    loop (0 = play once, hold the last); frame_s : seconds per frame; reversed :
    played last to first (Quake 3 negative numFrames).
    """

    name: str
    first: int
    count: int
    loop: int = 0
    frame_s: float = 0.1
    reversed: bool = False
    fps: float = 10.0

    def keys(self) -> tuple[np.ndarray, np.ndarray]:
        """times (K,) seconds and model frames (K,) int64 of the clip as played.

        A looping clip gets one more key, one frame after the last, holding the
        frame the loop returns to, so keyframe lerp blends across the wrap.
        """
        steps = np.arange(self.count + (1 if self.loop > 0 else 0), dtype=np.int64)
        n = steps.copy()
        if self.loop > 0:
            n[-1] = self.count - self.loop
        frames = self.first + (self.count - 1 - n if self.reversed else n)
        return steps.astype(np.float64) * self.frame_s, frames

    def info(self) -> dict[str, Any]:
        """A row of the ``clips`` table shown by ``animkit info``."""
        return {"name": self.name, "first": self.first, "last": self.first + self.count - 1,
                "frames": self.count, "loop": self.loop, "fps": self.fps,
                "reversed": self.reversed, "duration_s": round(self.duration, 6)}

    @property
    def duration(self) -> float:
        """Seconds of the last key, ``keys()[0][-1]`` (= Animation.duration), without building the keys."""
        return float(self.count - 1 + (1 if self.loop > 0 else 0)) * self.frame_s


def weights_sampler(clip: Clip, num_targets: int, interpolation: str) -> Sampler:
    """The one-hot ``weights`` sampler playing ``clip`` over a mesh whose targets are its frames.

    Stored compact (``Sampler.one_hot``: the (K,) model frames, no (K, M) matrix).
    STEP gives frame animation (a stored frame exactly), LINEAR keyframe lerp.
    """
    times, frames = clip.keys()
    return Sampler.one_hot(times, frames, num_targets, interpolation)


# -- tags ----------------------------------------------------------------------------------------


def q3_lerp_tag(origin0: np.ndarray, axes0: np.ndarray, origin1: np.ndarray, axes1: np.ndarray,
                frac: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Quake 3's R_LerpTag: lerp origin and the three axis rows, then normalise each row.

    origin : (..., 3); axes : (..., 3, 3) rows axis[0..2]; frac in [0, 1] (the
    renderer's ``1 - backlerp``).  Returns origin (..., 3), axes (..., 3, 3).
    """
    f = np.asarray(frac, dtype=np.float64)
    origin = (1.0 - f[..., None]) * origin0 + f[..., None] * origin1
    axes = (1.0 - f[..., None, None]) * axes0 + f[..., None, None] * axes1
    norms = np.linalg.norm(axes, axis=-1, keepdims=True)
    np.divide(axes, norms, out=axes, where=norms > 0)  # as VectorNormalize: a zero row stays zero (not NaN)
    return origin, axes


def _svd_rotations(m: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> the nearest rotations, ``u @ diag(1, 1, d) @ vt`` of the SVD (d flips a reflection)."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    u[..., :, 2] *= np.where(d == 0, 1.0, d)[..., None]
    return u @ vt


_NEXT, _AFTER = [1, 2, 0], [2, 0, 1]
NEWTON_MIN = 32
"""Smallest batch ``nearest_rotations`` orthonormalises by Newton steps rather than one batched SVD."""


def _cofactors(r: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (N, 3, 3) cofactor matrices: row i is r[i+1] x r[i+2] (all rows, all N at once)."""
    x, y = r[:, _NEXT], r[:, _AFTER]
    return x[..., _NEXT] * y[..., _AFTER] - x[..., _AFTER] * y[..., _NEXT]


def nearest_rotations(m: np.ndarray, iterations: int = 30) -> np.ndarray:
    """(N, 3, 3) float64 matrices -> (N, 3, 3) the nearest rotation of each (least squares).

    Newton's iteration for the polar factor, ``R <- (R + R^-T) / 2`` (R^-T is
    the cofactor matrix over the determinant), vectorised over N; it converges
    quadratically to the SVD's ``u @ vt`` (within a few ulps; tag axes take 3
    steps), several times faster than a batched SVD.  Matrices that do not
    converge, are singular or mirror (negative determinant: then the nearest
    rotation is not the polar factor) take the SVD, and so do batches under
    ``NEWTON_MIN`` (there the SVD's one call costs less than the steps).
    """
    if m.shape[0] < NEWTON_MIN:
        return _svd_rotations(m.copy())
    r = m.copy()
    done = np.zeros(r.shape[0], bool)
    with np.errstate(all="ignore"):  # singular rows turn to NaN here and go to the SVD below
        det0 = np.einsum("ij,ij->i", r[:, 0], _cofactors(r)[:, 0])
        for _ in range(iterations):
            cof = _cofactors(r)
            det = np.einsum("ij,ij->i", r[:, 0], cof[:, 0])
            step = 0.5 * (cof / det[:, None, None] - r)
            r += step
            done = np.abs(step).max(axis=(1, 2), initial=0.0) <= 1e-15
            if done.all():
                break
    redo = ~(done & (det0 > 0) & np.isfinite(r).all(axis=(1, 2)))
    if redo.any():
        r[redo] = _svd_rotations(m[redo])
    return r


def tag_rotations(axes: np.ndarray) -> np.ndarray:
    """(..., 3, 3) tag axis rows -> (..., 4) xyzw quaternions, hemisphere-continuous.

    The rotation's columns are axis[0], axis[1], axis[2] (formats.md 4.3); axes
    that are not exactly orthonormal are replaced by the nearest rotation (SVD).
    """
    m = np.swapaxes(np.asarray(axes, dtype=np.float64), -1, -2)
    q = matrix3_to_quat(nearest_rotations(m.reshape(-1, 3, 3)).reshape(m.shape))
    if q.ndim == 2 and len(q) > 1:  # keep neighbouring keys on one hemisphere
        flips = np.cumprod(np.where(np.sum(q[1:] * q[:-1], axis=-1) < 0, -1.0, 1.0))
        q[1:] *= flips[:, None]
    return q


#: default largest rotation (degrees) between two tag keys; bigger frame steps get Quake 3 keys in between.
TAG_MAX_STEP_DEG = 10.0


def segment_substeps(axes: np.ndarray, frames: np.ndarray, substeps: int, max_step_deg: float | None) -> np.ndarray:
    """(K-1,) keys per segment: at least ``substeps``, more where the tag turns more than ``max_step_deg``."""
    n = np.full(len(frames) - 1, max(int(substeps), 1), dtype=np.int64)
    if max_step_deg:
        q = tag_rotations(axes[frames])
        step = np.degrees(2.0 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0.0, 1.0)))
        n = np.maximum(n, np.ceil(step / max_step_deg).astype(np.int64))
    return n


def tag_samplers(origins: np.ndarray, axes: np.ndarray, clip: Clip, interpolation: str,
                 substeps: int = 1, max_step_deg: float | None = TAG_MAX_STEP_DEG) -> tuple[Sampler, Sampler]:
    """Translation and rotation samplers of one tag playing ``clip``.

    origins : (F, 3), axes : (F, 3, 3) of every model frame.  Keys sit at the
    clip's frames, so evaluation is exact there.  Between frames the Scene slerps
    the orthonormalised rotation while Quake 3 lerps and normalises the axis rows
    (``q3_lerp_tag``); the two agree closely for small turns but not for large
    ones (a 150 degree step differs by up to ~57 degrees halfway).  So a LINEAR
    segment gets ``max(substeps, ceil(turn / max_step_deg))`` keys computed with
    ``q3_lerp_tag`` at k/n of the segment: exact there, and within a fraction of
    a degree of Quake 3 in between (see benchmarks/bench_quake.py).  Origins
    are lerped by both, so they match Quake 3 at every time.
    """
    times, frames = clip.keys()
    if interpolation != "LINEAR" or len(times) < 2:
        return Sampler(times, origins[frames], interpolation), Sampler(times, tag_rotations(axes[frames]), interpolation)
    n = segment_substeps(axes, frames, substeps, max_step_deg)
    seg = np.repeat(np.arange(len(n)), n)
    frac = (np.arange(seg.shape[0]) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    a, b = frames[:-1][seg], frames[1:][seg]
    o, x = q3_lerp_tag(origins[a], axes[a], origins[b], axes[b], frac)
    t = np.append(times[:-1][seg] + frac * np.diff(times)[seg], times[-1])
    o = np.vstack([o, origins[frames[-1]][None]])
    x = np.concatenate([x, axes[frames[-1]][None]])
    return Sampler(t, o, interpolation), Sampler(t, tag_rotations(x), interpolation)


# -- skins, shaders, textures --------------------------------------------------------------------


def surface_key(name: str) -> str:
    """ioq3's surface name for skin matching: lower case, a final ``_x`` cut off."""
    key = name.lower()
    if len(key) > 2 and key[-2] == "_":
        key = key[:-2]
    return key


def parse_skin(text: str) -> dict[str, str]:
    """``.skin`` lines ``surface,texture`` -> {surface_key: texture}; tag lines are skipped."""
    out: dict[str, str] = {}
    for line in text.replace("\r", "\n").split("\n"):
        name, sep, tex = line.strip().partition(",")
        name, tex = name.strip(), tex.strip().strip('"')
        if not sep or not tex or name.lower().startswith("tag_"):
            continue
        out[surface_key(name)] = tex
    return out


def tree_root(path: str | os.PathLike[str]) -> Path:
    """The game-data root above a model (the folder holding ``models/``), else its folder.

    Texture names in Quake files are relative to that root; they are resolved
    only inside it.
    """
    p = Path(path).resolve()
    folder = p if p.is_dir() else p.parent
    for parent in (folder, *folder.parents):
        if parent.name.lower() == "models":
            return parent.parent
    return folder


_SHADER_TOKENS = re.compile(r'"[^"]*"|[{}]|[^\s{}]+')


def _shader_images(text: str) -> dict[str, str]:
    """{shader name (lower): first stage image} of one .shader script."""
    text = re.sub(r"/\*.*?\*/", " ", re.sub(r"//[^\n]*", " ", text), flags=re.S)
    out: dict[str, str] = {}
    depth, name, tokens = 0, "", _SHADER_TOKENS.findall(text)
    for i, tok in enumerate(tokens):
        if tok == "{":
            depth += 1
        elif tok == "}":
            depth = max(depth - 1, 0)
        elif depth == 0:
            name = tok.strip('"').lower()
        elif depth == 2 and tok.lower() in ("map", "clampmap", "animmap") and i + 1 < len(tokens):
            args = tokens[i + 1:i + 3]
            image = args[1] if tok.lower() == "animmap" and len(args) > 1 else args[0]
            if not image.startswith("$") and name and name not in out:
                out[name] = image.strip('"')
    return out


@lru_cache(maxsize=16)
def shader_table(root: str) -> dict[str, str]:
    """Every ``scripts/*.shader`` under ``root``: {shader name: image}."""
    out: dict[str, str] = {}
    folders = [e for e in Path(root).iterdir() if e.name.lower() == "scripts" and e.is_dir()]
    for folder in folders:
        for f in sorted(folder.iterdir()):
            if f.suffix.lower() == ".shader" and f.is_file():
                for k, v in _shader_images(f.read_text("latin-1")).items():
                    out.setdefault(k, v)
    return out


def resolve_texture(root: Path, name: str) -> tuple[str, Path | None]:
    """A skin/shader name -> (image name, file inside ``root`` or None).

    Like ioq3: a shader script of that name (extension dropped) gives its first
    stage image; otherwise the name is an image, tried as given and then with
    .tga / .jpg (and the other usual extensions).
    """
    if not name:
        return name, None
    stem = re.sub(r"\.[A-Za-z0-9]{2,4}$", "", name.replace("\\", "/")).lower()
    image = shader_table(str(root)).get(stem, name)
    found = resolve_inside(root, image, IMAGE_EXTENSIONS)
    if found is None and image != name:
        found = resolve_inside(root, name, IMAGE_EXTENSIONS)
    return image, found


def texture_material(root: Path, surface: str, name: str,
                     resolved: dict[str, tuple[str, Path | None]] | None = None) -> Material:
    """A Material for ``surface`` showing texture ``name`` resolved inside ``root``.

    ``resolved``: a dict kept by the caller for one file, so that surfaces naming
    the same texture look it up on disk once.
    """
    if resolved is None:
        image, found = resolve_texture(root, name)
    else:
        if name not in resolved:
            resolved[name] = resolve_texture(root, name)
        image, found = resolved[name]
    mat = Material(name=surface, textures={"diffuse": image} if image else {})
    if found is not None:
        mat.texture_paths["diffuse"] = str(found)
    if image != name:
        mat.extras["shader"] = name
    return mat


def read_header(data: bytes, magic: bytes, header: np.dtype, what: str, path: Any = None) -> np.void:
    """The fixed header record of an MD2/MD3 file, after the empty-file and magic checks."""
    if not data:
        raise FormatError("the file is empty", path, offset=0)
    if data[:4] != magic:
        raise FormatError(f"not an {what} file (magic {bytes(data[:4])!r}, expected {magic!r})", path, offset=0)
    return read_array(data, 0, header, 1, f"{what} header", path)[0]


# -- the study's memory comparison ---------------------------------------------------------------


def memory_comparison(file_frame_bytes: int, num_frames: int, render_vertices: int,
                      joints: int = SKELETON_JOINTS) -> dict[str, Any]:
    """Bytes of the same motion three ways (the explicit-vs-skeletal study).

    file_frame_bytes : the file's own packed frames; float32 frames : positions
    and normals of every render vertex in every frame, (F, V, 6) float32; as a
    skeleton : one rotation (4 floats) and translation (3 floats) key per joint
    per frame, plus the binding (4 influences per vertex: float32 weight and
    uint16 index) and a 4x4 float32 inverse bind matrix per joint.
    """
    float_frames = num_frames * render_vertices * 6 * 4
    keys = num_frames * joints * 7 * 4
    binding = render_vertices * 4 * (4 + 2) + joints * 64
    return {
        "frames": num_frames,
        "render_vertices": render_vertices,
        "file_frames_bytes": int(file_frame_bytes),
        "float32_frames_bytes": int(float_frames),
        "skeleton_joints_assumed": joints,
        "skeleton_bytes": int(keys + binding),
        "float32_vs_file": round(float_frames / max(file_frame_bytes, 1), 2),
        "float32_vs_skeleton": round(float_frames / max(keys + binding, 1), 2),
    }


def with_interpolation(animation: Animation, interpolation: str) -> Animation:
    """A copy of ``animation`` whose samplers use ``interpolation`` (STEP = frame animation, LINEAR = lerp).

    Key times, values and frames are shared with the original (data is shared, not copied).
    """
    samplers = [s.with_interpolation(interpolation) for s in animation.samplers]
    return Animation(animation.name, samplers, list(animation.channels), dict(animation.extras))


def tag_lerp_deviation(origins: np.ndarray, axes: np.ndarray, clip: Clip, translation: Sampler, rotation: Sampler,
                       fractions: np.ndarray | None = None) -> tuple[float, float]:
    """How far a tag's samplers are from Quake 3's R_LerpTag while ``clip`` plays.

    Samples every frame step of the clip at ``fractions`` (default 0, 1/8 ... 7/8)
    and returns (largest origin distance in Quake units, largest angle in degrees
    between the sampled rotation and the normalised-lerp axes, orthonormalised).
    """
    from animkit.anim.sampling import sample
    from animkit.scene.transforms import quat_to_matrix3

    times, frames = clip.keys()
    if len(times) < 2:
        return 0.0, 0.0
    f = np.arange(8) / 8.0 if fractions is None else np.asarray(fractions, dtype=np.float64)
    seg = np.repeat(np.arange(len(times) - 1), len(f))
    frac = np.tile(f, len(times) - 1)
    t = times[seg] + frac * np.diff(times)[seg]
    o, x = q3_lerp_tag(origins[frames[seg]], axes[frames[seg]], origins[frames[seg + 1]], axes[frames[seg + 1]], frac)
    ref = quat_to_matrix3(tag_rotations(x))
    got = quat_to_matrix3(sample(rotation, t, rotation=True))
    cos = (np.einsum("nij,nij->n", got, ref) - 1.0) / 2.0
    dist = np.linalg.norm(sample(translation, t) - o, axis=1)
    return float(dist.max()), float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())
