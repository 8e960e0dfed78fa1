"""The runtime: array-in / array-out sampling, posing, skinning and morphing; IK and foot placement."""

from animkit.anim.evaluate import evaluate
from animkit.anim.footplant import FootPlanter, Planted
from animkit.anim.frame import Frame, MeshFrame
from animkit.anim.hierarchy import world_matrices
from animkit.anim.ik import aim, apply_corrections, chain_corrections, fabrik, two_bone_ik
from animkit.anim.morph import frame_lerp, morph
from animkit.anim.playback import clip_time
from animkit.anim.player import Crowd, Player
from animkit.anim.pose import Pose, PosePlan, sample_pose
from animkit.anim.sampling import sample, slerp
from animkit.anim.skinning import dual_quaternion, linear_blend, skin_palette
from animkit.anim.terrain import Terrain

__all__ = [
    "Crowd",
    "FootPlanter",
    "Frame",
    "MeshFrame",
    "Planted",
    "Player",
    "Pose",
    "PosePlan",
    "Terrain",
    "aim",
    "apply_corrections",
    "chain_corrections",
    "clip_time",
    "dual_quaternion",
    "evaluate",
    "fabrik",
    "frame_lerp",
    "linear_blend",
    "morph",
    "sample",
    "sample_pose",
    "skin_palette",
    "slerp",
    "two_bone_ik",
    "world_matrices",
]
