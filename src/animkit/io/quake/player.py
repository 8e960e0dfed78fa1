"""Quake 3 players: ``lower.md3`` + ``upper.md3`` + ``head.md3`` + ``animation.cfg`` + skins.

Spec: ioquake3 ``code/cgame/cg_players.c`` (CG_ParseAnimationFile, CG_RegisterClientModelname,
CG_Player's tag chain), ``cg_ents.c`` (CG_PositionEntityOnTag), ``game/bg_public.h``
(animNumber_t) and assimp's multipart MD3 loading; the format page is docs/formats/md3.md.

Assembly (one Scene, Quake Z-up turned to +Y up at the root)::

    root -> lower part -> lower:tag_torso -> upper part -> upper:tag_head -> head part
                                                        -> upper:tag_weapon -> weapon (optional)

A part hangs from its parent's tag node with an identity local transform, so its
world transform is the tag's (CG_PositionEntityOnTag with identity local axes; the
game's extra torso/head turning is not part of a static model).  The part's own copy
of the tag it hangs from is dropped (ioq3 ignores it, assimp removes it).

Animations: one per ``animation.cfg`` entry (BOTH_* drive legs and torso, TORSO_*
the upper part, LEGS_* the lower part, after the legs frame-offset rule), the
derived LEGS_BACKCR / LEGS_BACKWALK, and first of all ``LEGS_IDLE+TORSO_STAND``.
``player_animation(scene, legs, torso)`` combines any legs clip with any torso clip.
Looping clips get one extra key back to the loop start; ``Animation.extras["clip"]``
keeps first frame, count, looping frames and fps.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from animkit.errors import FormatError, SourcePath
from animkit.io.paths import resolve_inside
from animkit.io.quake.common import QUAKE_TO_GLTF, Clip, memory_comparison
from animkit.io.quake.md3 import Part, add_part, drop_weightless, part_channels, read, surface_info
from animkit.io.quake.skins import parse_skin, tree_root
from animkit.io.quake.tags import TAG_MAX_STEP_DEG
from animkit.io.report import MemoryComparison, PlayerReport, QuakeClip, QuakeSurface
from animkit.scene.model import Animation, Channel, Node, Sampler, Scene

ANIMATION_NAMES = (
    "BOTH_DEATH1", "BOTH_DEAD1", "BOTH_DEATH2", "BOTH_DEAD2", "BOTH_DEATH3", "BOTH_DEAD3",
    "TORSO_GESTURE", "TORSO_ATTACK", "TORSO_ATTACK2", "TORSO_DROP", "TORSO_RAISE", "TORSO_STAND", "TORSO_STAND2",
    "LEGS_WALKCR", "LEGS_WALK", "LEGS_RUN", "LEGS_BACK", "LEGS_SWIM", "LEGS_JUMP", "LEGS_LAND", "LEGS_JUMPB",
    "LEGS_LANDB", "LEGS_IDLE", "LEGS_IDLECR", "LEGS_TURN",
    "TORSO_GETFLAG", "TORSO_GUARDBASE", "TORSO_PATROL", "TORSO_FOLLOWME", "TORSO_AFFIRMATIVE", "TORSO_NEGATIVE",
)
TORSO_GESTURE, LEGS_WALKCR, TORSO_GETFLAG = 6, 13, 25
REQUIRED_ENTRIES = 25
FOOTSTEPS = ("default", "normal", "boot", "flesh", "mech", "energy")
_TOKENS = re.compile(r'//[^\n]*|/\*.*?(?:\*/|\Z)|"[^"\n]*"|\S+', re.S)


@dataclass(frozen=True)
class AnimEntry:
    """One animation.cfg entry after the legs offset rule; ``line`` is 1-based."""

    index: int
    name: str
    first: int
    count: int
    loop: int
    fps: float
    reversed: bool = False
    line: int = 0

    @property
    def part(self) -> str:
        """"both", "torso" or "legs": which parts' frames the numbers count."""
        return self.name.split("_", 1)[0].lower()

    def clip(self, name: str | None = None, reversed: bool | None = None) -> Clip:
        """The entry as a Clip; frame duration is ioq3's integer milliseconds (1000 / fps)."""
        rev = self.reversed if reversed is None else reversed
        return Clip(name or self.name, self.first, self.count, self.loop, int(1000 / self.fps) / 1000.0, rev, self.fps)


@dataclass
class AnimationConfig:
    """A parsed animation.cfg: options and entries (index order, gestures filled in)."""

    entries: list[AnimEntry] = field(default_factory=list)
    sex: str = "m"
    footsteps: str = "default"
    headoffset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fixedlegs: bool = False
    fixedtorso: bool = False
    skip: int = 0
    warnings: list[str] = field(default_factory=list)


def _tokens(text: str) -> list[tuple[str, int]]:
    """COM_ParseExt-like tokens with their 1-based line; comments dropped."""
    out = []
    line, seen = 1, 0  # the newlines before ``seen`` are counted in ``line``
    for m in _TOKENS.finditer(text):
        tok = m.group(0)
        if tok.startswith("//") or tok.startswith("/*"):
            continue
        line += text.count("\n", seen, m.start())
        seen = m.start()
        out.append((tok.strip('"'), line))
    return out


def _number(tokens: list[tuple[str, int]], i: int, what: str, path: SourcePath, line: int, real: bool = False) -> float:
    if i >= len(tokens):
        raise FormatError(f"animation.cfg ends inside an entry: {what} is missing", path, line=line)
    tok, ln = tokens[i]
    try:
        return float(tok) if real else int(tok)
    except ValueError:
        raise FormatError(f"animation.cfg: {what} must be a number, not {tok!r}", path, line=ln) from None


def _options(cfg: AnimationConfig, tokens: list[tuple[str, int]], path: SourcePath) -> int:
    """Leading keyword lines; returns the index of the first numeric token."""
    i = 0
    while i < len(tokens) and not tokens[i][0][:1].isdigit() and tokens[i][0][:1] != "-":
        tok, line = tokens[i][0].lower(), tokens[i][1]
        if tok == "footsteps" and i + 1 < len(tokens):
            value = tokens[i + 1][0].lower()
            cfg.footsteps = value if value in FOOTSTEPS else cfg.footsteps
            if value not in FOOTSTEPS:
                cfg.warnings.append(f"line {line}: bad footsteps {value!r}")
            i += 2
        elif tok == "headoffset":
            x, y, z = (_number(tokens, i + k, "headoffset", path, line, True) for k in (1, 2, 3))
            cfg.headoffset = (x, y, z)
            i += 4
        elif tok == "sex" and i + 1 < len(tokens):
            cfg.sex = tokens[i + 1][0][:1].lower() if tokens[i + 1][0][:1].lower() in "fn" else "m"
            i += 2
        elif tok in ("fixedlegs", "fixedtorso"):
            setattr(cfg, tok, True)
            i += 1
        else:
            cfg.warnings.append(f"line {line}: unknown token {tokens[i][0]!r}")
            i += 1
    return i


def parse_animation_cfg(text: str, path: SourcePath = None) -> AnimationConfig:
    """animation.cfg -> AnimationConfig (CG_ParseAnimationFile, including the legs offset rule)."""
    cfg = AnimationConfig()
    tokens = _tokens(text)
    i = _options(cfg, tokens, path)
    raw: list[list[Any]] = []
    while len(raw) < len(ANIMATION_NAMES) and i < len(tokens):
        line = tokens[i][1]
        first, count, loop = (int(_number(tokens, i + k, what, path, line)) for k, what in
                              enumerate(("firstFrame", "numFrames", "loopFrames")))
        fps = _number(tokens, i + 3, "fps", path, line, True)
        if first < 0 or count == 0 or not 0 <= loop <= abs(count) or not 0 <= fps <= 1000:  # NaN fails too
            raise FormatError(f"animation.cfg entry {ANIMATION_NAMES[len(raw)]}: bad numbers {first} {count} {loop} {fps:g}"
                              + (" (fps above 1000: the frame time, 1000 / fps whole milliseconds, would be 0)"
                                 if fps > 1000 else ""), path, line=line)
        raw.append([first, count, loop, fps or 1.0, line])
        i += 4
    if len(raw) < REQUIRED_ENTRIES:
        raise FormatError(f"animation.cfg has {len(raw)} entries; Quake 3 needs at least {REQUIRED_ENTRIES}",
                          path, line=tokens[-1][1] if tokens else 1)
    cfg.skip = raw[LEGS_WALKCR][0] - raw[TORSO_GESTURE][0]
    for k, (first, count, loop, fps, line) in enumerate(raw):
        first -= cfg.skip if LEGS_WALKCR <= k < TORSO_GETFLAG else 0
        if first < 0:
            raise FormatError(f"animation.cfg entry {ANIMATION_NAMES[k]}: first frame {first + cfg.skip} is before the legs "
                              f"offset {cfg.skip} (LEGS_WALKCR's first frame - TORSO_GESTURE's)", path, line=line)
        cfg.entries.append(AnimEntry(k, ANIMATION_NAMES[k], first, abs(count), loop, fps, count < 0, line))
    gesture = cfg.entries[TORSO_GESTURE]
    for k in range(len(raw), len(ANIMATION_NAMES)):  # team gestures default to TORSO_GESTURE
        cfg.entries.append(AnimEntry(k, ANIMATION_NAMES[k], gesture.first, gesture.count, gesture.loop,
                                     gesture.fps, gesture.reversed, gesture.line))
    return cfg


def _check_ranges(cfg: AnimationConfig, frames: dict[str, int], path: SourcePath) -> None:
    for e in cfg.entries:
        for part in ("lower", "upper"):
            if e.part in ("both", "legs" if part == "lower" else "torso") and e.first + e.count > frames[part]:
                raise FormatError(f"animation.cfg {e.name}: frames {e.first}..{e.first + e.count - 1} are past "
                                  f"the {frames[part]} frames of {part}.md3", path, line=e.line)


# -- files --------------------------------------------------------------------------------------


def _find(folder: Path, name: str) -> Path | None:
    return resolve_inside(folder, name)


def _part_file(folder: Path, part: str, lod: int) -> Path:
    for name in ([f"{part}_{lod}.md3"] if lod else []) + [f"{part}.md3"]:
        found = _find(folder, name)
        if found is not None:
            return found
    raise FileNotFoundError(f"{folder}: no {part}.md3")


MAX_TEXT_FILE = 1 << 20
"""animation.cfg and .skin files larger than this are refused (Quake 3 reads an animation.cfg of at most
20,000 bytes and a skin of at most 32 surfaces; real ones are a few hundred bytes to a few KB)."""


def read_text_file(path: Path) -> str:
    """A player's animation.cfg or .skin as text (Latin-1, as Quake 3 reads bytes), at most ``MAX_TEXT_FILE``."""
    size = path.stat().st_size
    if size > MAX_TEXT_FILE:
        raise FormatError(f"{path.name} is {size} bytes; animkit reads at most {MAX_TEXT_FILE} "
                          "(Quake 3 reads an animation.cfg of at most 20,000)", path, offset=MAX_TEXT_FILE)
    return path.read_text("latin-1")


def _skin(folder: Path, part: str, skin: str | None) -> dict[str, str] | None:
    """The ``<part>_<skin>.skin`` mapping, or None (surfaces then use their shaders)."""
    if skin is None:
        return None
    found = _find(folder, f"{part}_{skin}.skin")
    if found is None:
        if skin == "default":
            return None
        raise FileNotFoundError(f"{folder}: no {part}_{skin}.skin")
    return parse_skin(read_text_file(found))


# -- assembly -----------------------------------------------------------------------------------


def _entry_animation(scene: Scene, parts: dict[str, Part], entry: AnimEntry, interpolation: str,
                     tags: tuple[int, float | None], name: str | None = None, reversed: bool | None = None) -> Animation:
    clip = entry.clip(name, reversed)
    samplers: list[Sampler] = []
    channels: list[Channel] = []
    for part in (("lower", "upper") if entry.part == "both" else ("lower",) if entry.part == "legs" else ("upper",)):
        channels += part_channels(parts[part], clip, interpolation, tags[0], samplers, tags[1])[1]
    return Animation(clip.name, samplers, drop_weightless(scene, channels), extras={"clip": clip.info(), "part": entry.part})


def _assemble(scene: Scene, folder: Path, head_folder: Path, skin: str | None, lod: int,
              weapon: Path | None) -> dict[str, Part]:
    root = tree_root(folder)
    scene.nodes.append(Node(name=folder.name, rotation=QUAKE_TO_GLTF, extras={"kind": "q3_player", "axes": "Quake Z-up"}))
    parts = {"lower": add_part(scene, read(_part_file(folder, "lower", lod)), "lower", 0, root, _skin(folder, "lower", skin))}
    for part, parent, tag, where in (("upper", "lower", "tag_torso", folder), ("head", "upper", "tag_head", head_folder)):
        if tag not in parts[parent].tag_nodes:  # the offset is the tags block's
            raise FormatError(f"{parent}.md3 has no {tag} to attach {part}.md3 to", _part_file(folder, parent, lod),
                              offset=parts[parent].md3.header.get("ofs_tags"))
        parts[part] = add_part(scene, read(_part_file(where, part, lod)), part, parts[parent].tag_nodes[tag],
                               tree_root(where), _skin(where, part, skin), skip_tags=(tag,))
    if weapon is not None:
        if "tag_weapon" not in parts["upper"].tag_nodes:
            raise FormatError("upper.md3 has no tag_weapon to attach the weapon to", _part_file(folder, "upper", lod),
                              offset=parts["upper"].md3.header.get("ofs_tags"))
        parts["weapon"] = add_part(scene, read(weapon), "weapon", parts["upper"].tag_nodes["tag_weapon"],
                                   tree_root(weapon), skip_tags=("tag_weapon",))
    return parts


def _info(folder: Path, cfg: AnimationConfig, parts: dict[str, Part], skin: str | None, lod: int,
          weapon: str | os.PathLike[str] | None = None) -> PlayerReport:
    clips = [QuakeClip(**{**e.clip().info(), "name": e.name, "part": e.part}) for e in cfg.entries]
    memory = [MemoryComparison(**memory_comparison(p.md3.file_frame_bytes(), p.md3.num_frames,
                                                   sum(s.xyz.shape[1] for s in p.md3.surfaces)), part=name)
              for name, p in parts.items()]
    return PlayerReport(
        file=str(folder), model=folder.name, skin=skin or "(shaders)", weapon=str(weapon) if weapon else "-",
        lod=lod, sex=cfg.sex, footsteps=cfg.footsteps, headoffset=" ".join(f"{v:g}" for v in cfg.headoffset),
        fixedlegs=cfg.fixedlegs, fixedtorso=cfg.fixedtorso, legs_frame_skip=cfg.skip,
        part_frames={k: p.md3.num_frames for k, p in parts.items()}, clips=clips,
        surfaces=[QuakeSurface(**s, part=k) for k, p in parts.items() for s in surface_info(p.md3)], memory=memory)


def load_player(folder: str | os.PathLike[str], skin: str | None = "default", lod: int = 0,
                weapon: str | os.PathLike[str] | None = None, head: str | os.PathLike[str] | None = None,
                interpolation: str = "LINEAR", tag_substeps: int = 1,
                tag_max_step_deg: float | None = TAG_MAX_STEP_DEG) -> Scene:
    """Assemble the Quake 3 player in ``folder`` (see the module docstring).

    skin : ``default``, ``red``, ``blue`` ... (the ``<part>_<skin>.skin`` files;
    None = surface shaders); lod : 0, 1 or 2 (``lower_1.md3`` ...; falls back to
    LOD 0); weapon : an .md3 attached at ``tag_weapon``; head : another player's
    folder to take the head from; interpolation : LINEAR (Quake 3's lerp) or STEP;
    tag_substeps, tag_max_step_deg : tag key density (see ``quake.tag_samplers``).
    """
    folder = Path(folder)
    if lod not in (0, 1, 2):
        raise ValueError(f"lod must be 0, 1 or 2, not {lod!r}")
    cfg_path = _find(folder, "animation.cfg")
    if cfg_path is None:
        raise FileNotFoundError(f"{folder}: no animation.cfg")
    cfg = parse_animation_cfg(read_text_file(cfg_path), cfg_path)
    if cfg.warnings:  # one warning however many (all of them stay in scene.extras["q3_player"]["config"])
        import warnings

        from animkit.errors import LossyConversionWarning

        more = f" (and {len(cfg.warnings) - 1} more)" if len(cfg.warnings) > 1 else ""
        warnings.warn(f"{cfg_path}: skipped {cfg.warnings[0]}{more}", LossyConversionWarning, stacklevel=2)
    scene = Scene(name=folder.name, source_format="q3player")
    parts = _assemble(scene, folder, Path(head) if head else folder, skin, lod, Path(weapon) if weapon else None)
    _check_ranges(cfg, {k: parts[k].md3.num_frames for k in ("lower", "upper")}, cfg_path)
    tags = (tag_substeps, tag_max_step_deg)
    scene.animations = [_entry_animation(scene, parts, e, interpolation, tags) for e in cfg.entries]
    for derived, source in (("LEGS_BACKCR", "LEGS_WALKCR"), ("LEGS_BACKWALK", "LEGS_WALK")):
        entry = cfg.entries[ANIMATION_NAMES.index(source)]
        scene.animations.append(_entry_animation(scene, parts, entry, interpolation, tags, derived, not entry.reversed))
    scene.extras["q3_player"] = {"parts": {k: p.nodes for k, p in parts.items()}, "config": cfg}
    scene.animations.insert(0, player_animation(scene, "LEGS_IDLE", "TORSO_STAND"))
    scene.source = _info(folder, cfg, parts, skin, lod, weapon)
    return scene


def player_animation(scene: Scene, legs: str = "LEGS_IDLE", torso: str = "TORSO_STAND") -> Animation:
    """One Animation: clip ``legs`` on the lower part and clip ``torso`` on the upper part.

    Both start at time 0; each holds its last key after its end.  ``legs`` may be
    a LEGS_* or BOTH_* clip, ``torso`` a TORSO_* or BOTH_* clip.
    """
    player = scene.extras.get("q3_player")
    if player is None:
        raise ValueError("player_animation needs a Quake 3 player Scene (animkit.load of a player folder)")
    samplers: list[Sampler] = []
    channels: list[Channel] = []
    extras: dict[str, Any] = {"kind": "q3_player_combined"}
    for name, part in ((legs, "lower"), (torso, "upper")):
        anim = scene.animation(name)
        assert anim is not None  # a player has animations, and a name that is none raised KeyError
        nodes = set(player["parts"][part])
        mine = [c for c in anim.channels if c.node in nodes]
        if not mine:
            raise ValueError(f"{name} does not animate the {part} part; use a "
                             f"{'LEGS_' if part == 'lower' else 'TORSO_'}* or BOTH_* clip")
        remap = {s: len(samplers) + k for k, s in enumerate(sorted({c.sampler for c in mine}))}
        samplers += [anim.samplers[s] for s in sorted(remap)]
        channels += [Channel(remap[c.sampler], c.node, c.path) for c in mine]
        extras["legs" if part == "lower" else "torso"] = anim.extras.get("clip", {"name": name})
    return Animation(f"{legs}+{torso}", samplers, channels, extras=extras)
