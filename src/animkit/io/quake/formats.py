"""The registry's three Quake formats: ``md2``, ``md3`` and ``q3player`` (a player folder).

Their readers and writers are imported when a file is loaded or saved, not when
the registry sniffs a file: a sniff is a comparison of four bytes.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from animkit.io.registry import Format

if TYPE_CHECKING:
    from animkit.scene.model import Animation, Scene

MD2_MAGIC, MD3_MAGIC = b"IDP2", b"IDP3"
PLAYER_PARTS = ("lower.md3", "upper.md3", "head.md3")


def load_md2(path: str | os.PathLike[str], **options: Any) -> Scene:
    from animkit.io.quake.md2 import load

    return load(path, **options)


def save_md2(scene: Scene, path: str | os.PathLike[str], **options: Any) -> None:
    """``animkit.io.quake.md2_write.save``: every clip baked at ``fps`` (default 10)."""
    from animkit.io.quake.md2_write import save

    save(scene, path, **options)


def load_md3(path: str | os.PathLike[str], **options: Any) -> Scene:
    from animkit.io.quake.md3 import load

    return load(path, **options)


def save_md3(scene: Scene, path: str | os.PathLike[str], **options: Any) -> None:
    """``animkit.io.quake.md3_write.save``: every clip baked at ``fps`` (default 15), with tags."""
    from animkit.io.quake.md3_write import save

    save(scene, path, **options)


def load_player(path: str | os.PathLike[str], **options: Any) -> Scene:
    from animkit.io.quake.player import load_player as load

    return load(path, **options)


def is_player_folder(path: Path) -> bool:
    """A Quake 3 player folder: lower.md3, upper.md3 and head.md3 (any case) side by side."""
    try:
        names = {e.name.lower() for e in os.scandir(path)}
    except OSError:
        return False
    return set(PLAYER_PARTS) <= names


def combine_player_clips(scene: Scene, legs: str = "LEGS_IDLE", torso: str = "TORSO_STAND") -> Animation:
    """One Animation playing clip ``legs`` on the lower body and ``torso`` on the upper (``player.player_animation``)."""
    from animkit.io.quake.player import player_animation

    return player_animation(scene, legs, torso)


MD2 = Format(
    name="md2",
    extensions=(".md2",),
    sniff=lambda head: head[:4] == MD2_MAGIC,
    load=load_md2,
    save=save_md2,
    description="Quake 2 model: vertex-animated frames grouped into named clips",
    options={"fps": "frames per second (10)", "interpolation": "LINEAR (lerp) or STEP (frames)",
             "clips": "[(name, first, count)] instead of grouping by frame names", "skin": "texture to use"},
    checks_finite=True,  # md2.checked_finite: the key times (what fps and clips make); the rest is finite by construction
)

MD3 = Format(
    name="md3",
    extensions=(".md3",),
    sniff=lambda head: head[:4] == MD3_MAGIC,
    load=load_md3,
    save=save_md3,
    description="Quake 3 model: vertex frames and tags",
    options={"fps": "rate of a single file's frames (15)", "interpolation": "LINEAR or STEP",
             "tag_substeps": "tag keys per frame (1)", "tag_max_step_deg": "densify tag keys past this turn (10)"},
    checks_finite=True,  # md3.checked_finite: the arrays that can hold NaN or infinity
)

PLAYER = Format(
    name="q3player",
    extensions=(),
    load=load_player,
    accepts_dir=is_player_folder,
    folder_members=("md3",),
    description="Quake 3 player: a folder of lower/upper/head .md3 + animation.cfg (a clip per part)",
    options={"interpolation": "LINEAR or STEP", "tag_substeps": "tag keys per frame (1)",
             "tag_max_step_deg": "densify tag keys past this turn (10)", "skin": "player skin (default)",
             "lod": "0, 1 or 2", "weapon": "an .md3 to attach at tag_weapon", "head": "folder of another player's head"},
    part_clips={"legs": "LEGS_IDLE", "torso": "TORSO_STAND"},
    combine_clips=combine_player_clips,
)

FORMATS = (MD2, MD3, PLAYER)
