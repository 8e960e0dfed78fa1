"""glTF materials and textures (pbrMetallicRoughness base colour; normal map).

Writing: the base colour texture comes from ``Material.texture_paths`` (the
resolved source file) or, for scenes read from a .glb, from
``Material.extras["embedded_textures"][slot] = {"mime_type", "data"}``.  PNG and
JPEG are kept as they are; anything else (TGA, BMP, PCX, DDS Pillow can open)
becomes PNG through Pillow.  A .glb embeds the image in its buffer; a .gltf
gets the image file beside it.  Old-style colours become a non-metallic
material; ambient, specular and shininess have no core glTF slot and are
reported as not carried over.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np

from animkit.errors import MissingDependencyError, require
from animkit.io.atomic import Outputs
from animkit.io.gltf.accessors import BufferBuilder
from animkit.scene.model import Material, Scene

BASE_SLOTS = ("diffuse", "base_color", "baseColor", "albedo")
NORMAL_SLOTS = ("normal", "normals")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8\xff"


COLORSPACE_CHUNKS = (b"iCCP", b"gAMA", b"cHRM", b"sBIT")


def plain_png(data: bytes) -> bytes:
    """The PNG without colour-space chunks (iCCP, gAMA, cHRM, sBIT), which the glTF validator reports as
    unsupported image features; the pixels are untouched.  A malformed chunk list is returned as it was."""
    out, at = [data[:8]], 8
    while at + 12 <= len(data):
        size = int.from_bytes(data[at:at + 4], "big")
        end = at + 12 + size
        if end > len(data):
            return data
        if data[at + 4:at + 8] not in COLORSPACE_CHUNKS:
            out.append(data[at:end])
        at = end
    return b"".join(out) if at == len(data) else data


def image_bytes(path: Path) -> tuple[bytes, str, str]:
    """(encoded bytes, MIME type, file extension) of an image file, converted to PNG unless PNG/JPEG."""
    data = path.read_bytes()
    if data.startswith(PNG_MAGIC):
        return plain_png(data), "image/png", ".png"
    if data.startswith(JPEG_MAGIC):
        return data, "image/jpeg", ".jpg"
    image_mod = require("PIL.Image", "converting textures to PNG", "render")
    with image_mod.open(io.BytesIO(data)) as img:
        img.load()
        mode = "RGBA" if ("A" in img.getbands() or img.mode in ("P", "PA")) else "RGB"
        buf = io.BytesIO()
        img.convert(mode).save(buf, format="PNG")
    return buf.getvalue(), "image/png", ".png"


class Images:
    """Adds each distinct source image once, embedded (.glb) or as a file beside a .gltf."""

    def __init__(self, gltf: Any, builder: BufferBuilder, out: Path, binary: bool, source: Path | None,
                 outputs: Outputs) -> None:
        self.outputs = outputs
        self.gltf, self.builder, self.out, self.binary = gltf, builder, out, binary
        self.source = source
        self.by_source: dict[Any, int] = {}
        self.names: set[str] = set()
        self.tried: dict[str, int] = {}  # stem + ext (lower case) -> the next suffix to try: n images of one name, O(n)

    def _file_name(self, stem: str, ext: str) -> str:
        """``stem`` + ``ext``, else ``stem_1`` + ``ext``, ``stem_2`` ...: the first not given out yet (any case)."""
        key = f"{stem}{ext}".lower()
        n = self.tried.get(key, 0)
        name = f"{stem}{ext}" if n == 0 else f"{stem}_{n}{ext}"
        while name.lower() in self.names:
            n += 1
            name = f"{stem}_{n}{ext}"
        self.tried[key] = n + 1
        self.names.add(name.lower())
        return name

    def add(self, key: Any, data: bytes, mime: str, stem: str, ext: str, source: Path | None) -> int:
        """Texture index for one image."""
        import pygltflib

        if key in self.by_source:
            return self.by_source[key]
        if self.binary:
            image = pygltflib.Image(bufferView=self.builder.add_bytes(data), mimeType=mime, name=stem)
        else:
            copy = source is not None and source.suffix.lower() == ext  # the file as it is, else the converted bytes
            wanted = source.read_bytes() if copy and source is not None else data
            name = self._file_name(stem, ext)
            target = self.out.parent / name
            while (not self.outputs.overwrite and target.exists() and not _holds(target, wanted)
                   and (source is None or source.resolve() != target.resolve())):
                name = self._file_name(stem, ext)  # another image holds the name (another model's): the next free one
                target = self.out.parent / name
            if source is not None and source.resolve() == target.resolve():
                pass  # the texture is already there
            elif _holds(target, wanted):
                pass  # another model in this folder wrote the same image under this name: shared, not overwritten
            else:
                tmp = self.outputs.reserve(target)
                if copy and source is not None:
                    shutil.copyfile(source, tmp)
                else:
                    tmp.write_bytes(data)
            image = pygltflib.Image(uri=quote(name), name=stem)
        self.gltf.images.append(image)
        self.gltf.textures.append(pygltflib.Texture(source=len(self.gltf.images) - 1))
        self.by_source[key] = len(self.gltf.textures) - 1
        return self.by_source[key]


def _holds(path: Path, data: bytes) -> bool:
    """Whether ``path`` is a file with exactly the bytes ``data``."""
    try:
        return path.stat().st_size == len(data) and path.read_bytes() == data
    except OSError:
        return False


def locate(path: str, source: Path | None) -> Path:
    """A texture path as the loader gave it: absolute as is; relative under the model's folder
    or the nearest folder above it that has it (Quake paths are relative to the game root)."""
    p = Path(path)
    if p.is_absolute() or source is None:
        return p
    start = source.resolve()
    folder = start if start.is_dir() else start.parent
    for base in (folder, *folder.parents):
        if (base / p).is_file():
            return base / p
    return p


def _texture(images: Images, mat: Material, slots: tuple[str, ...], label: str, lost: list[str]) -> int | None:
    embedded = mat.extras.get("embedded_textures") or {}
    for slot in slots:
        if slot in mat.texture_paths:
            src = locate(mat.texture_paths[slot], images.source)
            try:
                data, mime, ext = image_bytes(src)
            except (OSError, ValueError, MissingDependencyError) as exc:
                lost.append(f"{label}: texture {src.name!r} could not be read or converted ({exc}); not carried")
                return None
            return images.add(str(src.resolve()), data, mime, src.stem, ext, src)
        if slot in embedded and isinstance(embedded[slot], dict) and embedded[slot].get("data"):
            entry = embedded[slot]
            mime = entry.get("mime_type", "image/png")
            ext = ".jpg" if mime == "image/jpeg" else ".png"
            stem = Path(mat.textures.get(slot, f"texture_{len(images.by_source)}")).stem or "texture"
            data = bytes(entry["data"])
            return images.add(id(entry["data"]), plain_png(data) if mime == "image/png" else data, mime, stem, ext, None)
        if slot in mat.textures:
            lost.append(f"{label}: texture {mat.textures[slot]!r} was not found beside the model; not carried")
            return None
    return None


def write_material(images: Images, m: int, mat: Material, lost: list[str]) -> Any:
    """One pygltflib Material."""
    import pygltflib

    label = f"material {m} ({mat.name!r})"
    color = np.clip(np.resize(np.asarray(mat.base_color, np.float64), 4), 0.0, 1.0)
    pbr = pygltflib.PbrMetallicRoughness(baseColorFactor=[float(c) for c in color], metallicFactor=0.0,
                                         roughnessFactor=1.0)
    out = pygltflib.Material(name=mat.name or None, pbrMetallicRoughness=pbr, doubleSided=bool(mat.double_sided))
    base = _texture(images, mat, BASE_SLOTS, label, lost)
    if base is not None:
        pbr.baseColorTexture = pygltflib.TextureInfo(index=base)
    normal = _texture(images, mat, NORMAL_SLOTS, label, lost)
    if normal is not None:
        out.normalTexture = pygltflib.NormalMaterialTexture(index=normal)
    if mat.emissive is not None:
        e = np.clip(np.resize(np.asarray(mat.emissive, np.float64), 3), 0.0, 1.0)
        if np.any(e > 0):
            out.emissiveFactor = [float(v) for v in e]
    if color[3] < 1.0:
        out.alphaMode = "BLEND"
    other = sorted(set(mat.textures) - set(BASE_SLOTS) - set(NORMAL_SLOTS))
    if other:
        lost.append(f"{label}: texture slots {', '.join(other)} have no core glTF equivalent; not carried")
    return out


def write_materials(gltf: Any, builder: BufferBuilder, scene: Scene, out: Path, binary: bool, lost: list[str],
                    source: Path | None = None, outputs: Outputs | None = None) -> None:
    """All materials; ``source`` is the model file (relative texture paths are found from there);
    ``outputs``: where a .gltf's texture files are reserved (written with the model as one unit)."""
    images = Images(gltf, builder, out, binary, source, outputs or Outputs(overwrite=True))
    dropped = 0
    for m, mat in enumerate(scene.materials):
        gltf.materials.append(write_material(images, m, mat, lost))
        dropped += bool(any(v is not None for v in (mat.specular, mat.shininess)) or (
            mat.ambient is not None and np.any(np.asarray(mat.ambient)[:3] != np.asarray(mat.base_color)[:3])))
    if dropped:
        lost.append(f"{dropped} materials: ambient / specular colour and shininess have no core glTF slot; not carried")


# -- reading ------------------------------------------------------------------------------------


def read_material(gltf: Any, m: int, folder: Path, image_data: Any) -> Material:
    """A Scene Material from glTF material ``m``; ``image_data(image_index) -> (name, path|None, bytes|None, mime)``."""
    src = gltf.materials[m]
    mat = Material(name=src.name or "", double_sided=bool(src.doubleSided))
    pbr = src.pbrMetallicRoughness
    if pbr is not None and pbr.baseColorFactor:
        mat.base_color = np.resize(np.asarray(pbr.baseColorFactor, np.float64), 4)
    if src.emissiveFactor and any(src.emissiveFactor):
        mat.emissive = np.asarray(src.emissiveFactor, np.float64)
    slots = [("diffuse", pbr.baseColorTexture if pbr is not None else None), ("normal", src.normalTexture)]
    for slot, info in slots:
        if info is None or not isinstance(info.index, int) or not 0 <= info.index < len(gltf.textures or []):
            continue
        source = gltf.textures[info.index].source
        if not isinstance(source, int):
            continue
        name, path, data, mime = image_data(source)
        mat.textures[slot] = name
        if path is not None:
            mat.texture_paths[slot] = str(path)
        elif data is not None:
            mat.extras.setdefault("embedded_textures", {})[slot] = {"mime_type": mime, "data": data}
    return mat
