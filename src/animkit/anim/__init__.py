"""The runtime: array-in / array-out sampling, posing, skinning and morphing."""

from animkit.anim.evaluate import Frame, MeshFrame, evaluate
from animkit.anim.hierarchy import world_matrices
from animkit.anim.morph import frame_lerp, morph
from animkit.anim.playback import clip_time
from animkit.anim.player import Crowd, Player
from animkit.anim.pose import Pose, PosePlan, sample_pose
from animkit.anim.sampling import sample, slerp
from animkit.anim.skinning import dual_quaternion, linear_blend, skin_palette

__all__ = [
    "Crowd",
    "Frame",
    "MeshFrame",
    "Player",
    "Pose",
    "PosePlan",
    "clip_time",
    "dual_quaternion",
    "evaluate",
    "frame_lerp",
    "linear_blend",
    "morph",
    "sample",
    "sample_pose",
    "skin_palette",
    "slerp",
    "world_matrices",
]
