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

from animkit.anim.evaluate import Frame, MeshFrame, evaluate
from animkit.anim.player import Crowd, Player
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
from animkit.io.registry import Format, formats, load, register, save
from animkit.scene.model import (
    Animation,
    Channel,
    Material,
    Mesh,
    Node,
    Sampler,
    Scene,
    Skin,
)
from animkit.scene.validate import validate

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
