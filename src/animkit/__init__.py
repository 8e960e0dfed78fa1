"""animkit: game-character animation for Python.

Load DirectX .x, 3D Studio .3ds, Quake .md2/.md3, BVH and glTF into one
glTF-shaped ``Scene``; play it as frame, keyframe, tagged or skeletal
animation; measure what each method costs.

    >>> import animkit
    >>> scene = animkit.demo_character()
    >>> frame = animkit.evaluate(scene, "walk", 0.5)
    >>> frame.meshes[0].positions.shape[1]
    3
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from animkit.errors import (
    AnimkitError,
    FormatError,
    FormatLimitError,
    LossyConversionWarning,
    MissingDependencyError,
    OutputExistsError,
    SlowPathWarning,
    UnsupportedFeatureError,
    ValidationError,
)

if TYPE_CHECKING:
    from animkit.anim.evaluate import evaluate
    from animkit.anim.frame import Frame, MeshFrame
    from animkit.anim.player import Crowd, Player
    from animkit.io.registry import Format, formats, load, register, save
    from animkit.scene.model import Animation, Channel, Material, Mesh, Node, Sampler, Scene, Skin
    from animkit.scene.validate import validate

_LAZY = {
    "animkit.anim.evaluate": ("Frame", "MeshFrame", "evaluate"),
    "animkit.anim.player": ("Crowd", "Player"),
    "animkit.io.registry": ("Format", "formats", "load", "register", "save"),
    "animkit.scene.model": ("Animation", "Channel", "Material", "Mesh", "Node", "Sampler", "Scene", "Skin"),
    "animkit.scene.validate": ("validate",),
}
"""Imported on first use (PEP 562), so ``animkit --help`` and ``import animkit`` do not load NumPy."""
_HOME = {name: module for module, names in _LAZY.items() for name in names}


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module 'animkit' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*__all__, *(n for n in globals() if n.startswith("__"))})


__version__ = "0.1.0"


def demo_character() -> Scene:
    """The built-in demo humanoid (made by code), with its walk and wave clips."""
    from animkit.demo.character import build_character

    return build_character()


__all__ = [
    "Animation",
    "AnimkitError",
    "Channel",
    "Crowd",
    "Format",
    "FormatError",
    "FormatLimitError",
    "Frame",
    "LossyConversionWarning",
    "Material",
    "Mesh",
    "MeshFrame",
    "MissingDependencyError",
    "Node",
    "OutputExistsError",
    "Player",
    "Sampler",
    "Scene",
    "Skin",
    "SlowPathWarning",
    "UnsupportedFeatureError",
    "ValidationError",
    "__version__",
    "demo_character",
    "evaluate",
    "formats",
    "load",
    "register",
    "save",
    "validate",
]
