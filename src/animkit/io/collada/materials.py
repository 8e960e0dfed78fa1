"""COLLADA effects, images and materials -> ``Material``.

Read: ``profile_COMMON`` techniques (phong, blinn, lambert, constant): diffuse colour or
texture, specular, emission, ambient, shininess, transparency; ``double_sided`` from the
Google Earth / Max / FCollada extras.  A diffuse ``<texture texture="...">`` is followed
through ``sampler2D`` -> ``surface`` -> ``<init_from>`` to an ``<image>`` (or names the image
directly); its file name is resolved inside the model's folder only (``resolve_inside``),
or, for a ``.zae``, taken from the archive (PNG / JPEG kept as embedded bytes for glTF
export).  Other profiles (GLSL, CG, GLES) are not read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote
from xml.etree.ElementTree import Element

import numpy as np

from animkit.io.collada.reader import Reader, child
from animkit.io.paths import resolve_inside
from animkit.scene.model import Material

SHADERS = ("phong", "blinn", "lambert", "constant")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8\xff"


@dataclass
class EffectDef:
    """The parts of a ``<profile_COMMON>`` effect a glTF material can carry: colours, texture, shininess, transparency."""

    diffuse: np.ndarray | None = None
    diffuse_texture: str = ""
    specular: np.ndarray | None = None
    emission: np.ndarray | None = None
    ambient: np.ndarray | None = None
    shininess: float | None = None
    transparency: float | None = None
    transparent: np.ndarray | None = None
    opaque: str = "A_ONE"
    double_sided: bool = False



def read_image(r: Reader, el: Element) -> tuple[str, str]:
    """(image id, the file name ``<init_from>`` gives: 1.4 text or 1.5 ``<ref>``, URI-decoded)."""
    init = child(el, "init_from")
    text = ""
    if init is not None:
        ref = child(init, "ref")
        text = ((ref.text if ref is not None else init.text) or "").strip()
    text = unquote(text)
    for prefix in ("file:///", "file://", "file:"):
        if text.lower().startswith(prefix):
            text = text[len(prefix):]
            break
    return el.get("id", ""), text


def _color(values: np.ndarray | None) -> np.ndarray | None:
    """A ``<color>``'s numbers as RGBA: the first four, alpha 1 when only three (None: no colour, or no number)."""
    if values is None or not values.size:
        return None
    rgba = np.ones(4)
    rgba[:min(values.size, 4)] = values[:4]
    return rgba


def _float(values: np.ndarray | None) -> float | None:
    return float(values[0]) if values is not None and values.size else None


COLOURED = ("diffuse", "specular", "emission", "ambient", "shininess", "transparency", "transparent")
"""The shader's children read: a ``<color>`` in each, but a ``<float>`` in shininess and transparency."""


def _shader_numbers(r: Reader, shader: Element) -> dict[str, np.ndarray]:
    """The numbers of the ``<color>`` / ``<float>`` of each of ``COLOURED`` the shader holds, read in one pass
    (``Reader.floats_of``, in that order: the first error is the one reading them in turn gives)."""
    found = []
    for name in COLOURED:
        el = child(shader, name)
        number = child(el, "float" if name in ("shininess", "transparency") else "color") if el is not None else None
        if number is not None:
            found.append((name, number))
    values = r.floats_of([el for _, el in found], [None] * len(found))
    return {name: v for (name, _), v in zip(found, values, strict=True)}


def _texture_image(effect: Element, texture: str) -> str:
    """The image id a ``<texture texture=...>`` means: through sampler2D and surface newparams, else itself."""
    params = {p.get("sid", ""): p for p in effect.iter("newparam")}
    name = texture
    for _ in range(4):  # sampler2D -> surface -> image
        p = params.get(name)
        if p is None:
            return name
        sampler, surface = p.find("sampler2D"), p.find("surface")
        if sampler is not None:
            src = sampler.find("source")
            inst = sampler.find("instance_image")
            name = (src.text or "").strip() if src is not None else (inst.get("url", "").lstrip("#") if inst is not None
                                                                      else "")
        elif surface is not None:
            init = surface.find("init_from")
            return (init.text or "").strip() if init is not None else ""
        else:
            return name
    return name


def read_effect(r: Reader, el: Element) -> EffectDef:
    out = EffectDef()
    technique = next((t for c in el if c.tag == "profile_COMMON" for t in c if t.tag == "technique"), None)
    shader = next((c for c in technique if c.tag in SHADERS), None) if technique is not None else None
    if shader is None:
        return out
    numbers = _shader_numbers(r, shader)
    diffuse = child(shader, "diffuse")
    out.diffuse = _color(numbers.get("diffuse"))
    tex = child(diffuse, "texture") if diffuse is not None else None
    texture = tex.get("texture") if tex is not None else None
    if texture:
        out.diffuse_texture = _texture_image(el, texture)
    out.specular = _color(numbers.get("specular"))
    out.emission = _color(numbers.get("emission"))
    out.ambient = _color(numbers.get("ambient"))
    out.shininess = _float(numbers.get("shininess"))
    out.transparency = _float(numbers.get("transparency"))
    transparent = child(shader, "transparent")
    out.transparent = _color(numbers.get("transparent"))
    out.opaque = (transparent.get("opaque", "A_ONE") if transparent is not None else "A_ONE").upper()
    flags = [(d.text or "").strip() for d in el.iter("double_sided")]
    out.double_sided = any(f in ("1", "true") for f in flags)
    return out


def opacity(effect: EffectDef) -> float:
    """Alpha from ``<transparent>`` and ``<transparency>`` (COLLADA's A_ONE / RGB_ZERO modes); the diffuse
    colour's own alpha is not opacity.  Without ``<transparent>``, or when the result would make the surface
    invisible (exporters that write transparency 0 for opaque), 1."""
    if effect.transparent is None:
        return 1.0
    factor = 1.0 if effect.transparency is None else effect.transparency
    if effect.opaque.startswith("RGB"):
        alpha = 1.0 - float(np.mean(effect.transparent[:3])) * factor
    else:
        alpha = float(effect.transparent[3]) * factor
    alpha = float(np.clip(alpha, 0.0, 1.0))
    return alpha if alpha > 0.0 else 1.0


def make_material(name: str, effect: EffectDef | None, images: dict[str, str], folder: Path | None,
                  archive: dict[str, bytes] | None, by_file_name: dict[str, str]) -> Material:
    """A ``Material`` from an effect; the diffuse image resolved inside ``folder`` (or in the .zae's members;
    ``by_file_name``: their ``member_names``)."""
    mat = Material(name)
    if effect is None:
        return mat
    if effect.diffuse is not None:
        mat.base_color = np.clip(effect.diffuse, 0.0, 1.0)
    mat.base_color[3] = opacity(effect)
    mat.specular, mat.emissive, mat.ambient = effect.specular, effect.emission, effect.ambient
    mat.shininess = effect.shininess
    mat.double_sided = effect.double_sided
    if effect.transparency is not None:
        mat.extras["collada_transparency"] = effect.transparency
    if effect.diffuse_texture:
        image = images.get(effect.diffuse_texture, effect.diffuse_texture)
        if image:
            mat.textures["diffuse"] = image
            _attach(mat, image, folder, archive, by_file_name)
    return mat


def _attach(mat: Material, image: str, folder: Path | None, archive: dict[str, bytes] | None,
            by_file_name: dict[str, str]) -> None:
    if archive is not None:
        key = _member(image, archive, by_file_name)
        if key is not None:
            data = archive[key]
            mime = "image/png" if data.startswith(PNG_MAGIC) else "image/jpeg" if data.startswith(JPEG_MAGIC) else ""
            if mime:
                mat.extras["embedded_textures"] = {"diffuse": {"mime_type": mime, "data": data}}
            mat.extras["zae_member"] = key
            return
    found = resolve_inside(folder, image) if folder is not None else None
    if found is not None:
        mat.texture_paths["diffuse"] = str(found)


def member_names(archive: dict[str, bytes]) -> dict[str, str]:
    """Each member's file name, lower case -> the first member of that name (made once a load: a scan of the
    members for every material cost materials x members)."""
    out: dict[str, str] = {}
    for k in archive:
        out.setdefault(k.rpartition("/")[2].lower(), k)
    return out


def _member(image: str, archive: dict[str, bytes], by_file_name: dict[str, str]) -> str | None:
    """The archive member an image name means: the path as written (``./`` dropped), else by file name."""
    name = image.replace("\\", "/")
    while name.startswith("./"):
        name = name[2:]
    if name in archive:
        return name
    return by_file_name.get(name.rpartition("/")[2].lower())

