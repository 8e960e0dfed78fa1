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
from animkit.scene.report import Change, SourceReport
from animkit.scene.validate import validate

__all__ = [
    "Animation",
    "Change",
    "Channel",
    "Material",
    "Mesh",
    "Node",
    "Sampler",
    "Scene",
    "Skin",
    "SourceReport",
    "sort_nodes",
    "validate",
]
