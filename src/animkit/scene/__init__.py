"""The Scene model: data classes, transform maths, normalisation and validation."""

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
from animkit.scene.normalize import sort_nodes
from animkit.scene.validate import validate

__all__ = [
    "Animation",
    "Channel",
    "Material",
    "Mesh",
    "Node",
    "Sampler",
    "Scene",
    "Skin",
    "sort_nodes",
    "validate",
]
