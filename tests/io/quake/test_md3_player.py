"""Quake 3 players: animation.cfg, assembly at tags, legs and torso playing apart, weapons, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit import cli
from animkit.anim.evaluate import evaluate
from animkit.io.quake import md3
from animkit.io.quake import player as q3player
from animkit.io.quake.common import Clip
from animkit.io.quake.player import parse_animation_cfg
from animkit.io.quake.tags import tag_lerp_deviation
from helpers import corpus_dir
from test_md3 import surface, write_md3

CFG_EXAMPLE = """// test player
sex m
footsteps normal
0 1 0 10 // BOTH_DEATH1
1 1 0 10 // BOTH_DEAD1
0 1 0 10 // BOTH_DEATH2
1 1 0 10 // BOTH_DEAD2
0 1 0 10 // BOTH_DEATH3
1 1 0 10 // BOTH_DEAD3
2 1 0 10 // TORSO_GESTURE   (upper frame 2)
2 1 0 10 // TORSO_ATTACK
2 1 0 10 // TORSO_ATTACK2
2 1 0 10 // TORSO_DROP
2 1 0 10 // TORSO_RAISE
2 1 1 10 // TORSO_STAND
2 1 1 10 // TORSO_STAND2
3 1 1 10 // LEGS_WALKCR     (virtual 3 -> lower frame 2, skip = 3 - 2 = 1)
3 1 1 10 // LEGS_WALK
3 1 1 10 // LEGS_RUN
3 1 1 10 // LEGS_BACK
3 1 1 10 // LEGS_SWIM
3 1 0 10 // LEGS_JUMP
3 1 0 10 // LEGS_LAND
3 1 0 10 // LEGS_JUMPB
3 1 0 10 // LEGS_LANDB
3 1 1 10 // LEGS_IDLE
3 1 1 10 // LEGS_IDLECR
3 1 1 10 // LEGS_TURN
"""


def _players():
    return corpus_dir() / "openarena" / "models" / "players"


def _shotgun():
    return corpus_dir() / "openarena" / "models" / "weapons2" / "shotgun" / "shotgun.md3"


def _rest(scene: animkit.Scene) -> animkit.Frame:
    return evaluate(scene, animkit.Animation("rest"), 0.0)


def _quake_to_gltf(p: np.ndarray) -> np.ndarray:
    """Quake (Z up, facing +X, left +Y) -> glTF (Y up, facing +Z, left +X)."""
    return np.array([p[1], p[2], p[0]])


# -- animation.cfg -------------------------------------------------------------------------------------------


def test_cfg_example_from_the_fact_sheet():
    cfg = parse_animation_cfg(CFG_EXAMPLE)
    assert (cfg.sex, cfg.footsteps, cfg.skip) == ("m", "normal", 1)
    assert len(cfg.entries) == 31
    by = {e.name: e for e in cfg.entries}
    assert all(by[n].first == 2 for n in q3player.ANIMATION_NAMES[13:25])  # legs offset rule
    assert by["BOTH_DEAD1"].first == 1 and by["TORSO_STAND"].first == 2  # not adjusted
    assert by["TORSO_NEGATIVE"] == q3player.AnimEntry(30, "TORSO_NEGATIVE", 2, 1, 0, 10.0, False, by["TORSO_GESTURE"].line)
    assert by["LEGS_RUN"].line == 19


def test_cfg_of_gargoyle():
    text = (_players() / "gargoyle" / "animation.cfg").read_text()
    cfg = parse_animation_cfg(text)
    by = {e.name: e for e in cfg.entries}
    assert cfg.skip == 155 - 95
    assert cfg.headoffset == (7.0, 0.0, 0.0) and cfg.footsteps == "flesh" and cfg.sex == "m"
    assert (by["LEGS_RUN"].first, by["LEGS_RUN"].count, by["LEGS_RUN"].loop, by["LEGS_RUN"].fps) == (103, 10, 10, 18.0)
    assert (by["TORSO_ATTACK"].first, by["TORSO_ATTACK"].count) == (132, 6)
    clip = by["LEGS_RUN"].clip()
    times, frames = clip.keys()
    assert clip.frame_s == 0.055  # ioq3's integer milliseconds: 1000 / 18 -> 55
    np.testing.assert_array_equal(frames, [*range(103, 113), 103])  # one more key back to the loop start
    np.testing.assert_allclose(times, np.arange(11) * 0.055)


def test_cfg_options_reversed_and_loop_tail():
    text = CFG_EXAMPLE.replace("sex m", "sex female\nfixedlegs\nheadoffset 1 2 3\nfootsteps bogus\nwhatever")
    text = text.replace("3 1 1 10 // LEGS_WALK\n", "8 -4 2 20 // LEGS_WALK\n")
    cfg = parse_animation_cfg(text)
    walk = cfg.entries[14]
    assert (walk.first, walk.count, walk.loop, walk.reversed) == (7, 4, 2, True)
    times, frames = walk.clip().keys()
    np.testing.assert_array_equal(frames, [10, 9, 8, 7, 8])  # reversed; the loop returns to the tail start
    assert cfg.sex == "f" and cfg.fixedlegs and cfg.headoffset == (1.0, 2.0, 3.0)
    assert cfg.footsteps == "normal" and len(cfg.warnings) == 2  # the later valid line wins; two warnings


@pytest.mark.parametrize(("old", "new", "line", "match"), [
    ("2 1 0 10 // TORSO_ATTACK\n", "2 x 0 10 // TORSO_ATTACK\n", 11, "numFrames must be a number"),
    ("3 1 1 10 // LEGS_TURN\n", "", 27, "24 entries"),
    ("3 1 1 10 // LEGS_TURN\n", "3 1 1\n", 28, "fps is missing"),
    ("1 1 0 10 // BOTH_DEAD1\n", "-1 1 0 10 // BOTH_DEAD1\n", 5, "bad numbers"),
    ("2 1 1 10 // TORSO_STAND\n", "2 1 5 10 // TORSO_STAND\n", 15, "bad numbers"),
])
def test_malformed_cfg_is_a_format_error_with_line(old, new, line, match):
    with pytest.raises(animkit.FormatError, match=match) as info:
        parse_animation_cfg(CFG_EXAMPLE.replace(old, new), "animation.cfg")
    assert info.value.line == line


# -- a synthetic player (formats.md 4.5) ----------------------------------------------------------------------


def _tri(frames: int) -> dict:
    return surface("body", np.array([[[0, 0, 0], [64, 0, 0], [0, 64, 0]]] * frames), [(0, 1, 2)])


def write_player(folder, cfg: str = CFG_EXAMPLE) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    lower_torso = np.array([[0, 0, 5], [0, 0, 5], [1, 0, 5]], float)
    (folder / "lower.md3").write_bytes(write_md3(3, {"tag_torso": lower_torso}, [_tri(3)]))
    upper_tags = {"tag_torso": np.zeros((3, 3)), "tag_head": np.array([[0, 0, 6]] * 3),
                  "tag_weapon": np.array([[2, 0, 3], [2, 0, 3], [2, 1, 3]])}
    (folder / "upper.md3").write_bytes(write_md3(3, upper_tags, [_tri(3)]))
    (folder / "head.md3").write_bytes(write_md3(1, {"tag_head": np.zeros((1, 3))}, [_tri(1)]))
    (folder / "animation.cfg").write_text(cfg)


def test_synthetic_player_assembles_as_the_fact_sheet_says(tmp_path):
    folder = tmp_path / "models" / "players" / "test"
    write_player(folder)
    (tmp_path / "weapon.md3").write_bytes(write_md3(1, {}, [_tri(1)]))
    scene = animkit.load(folder, weapon=tmp_path / "weapon.md3", skin=None)
    animkit.validate(scene)
    world = _rest(scene).node_world
    for node, expected in (("upper", (0, 0, 5)), ("head", (0, 0, 11)), ("weapon", (2, 0, 8))):
        np.testing.assert_allclose(world[scene.node_index(node)][:3, 3], _quake_to_gltf(np.array(expected)), atol=1e-6)
    assert [n.name for n in scene.nodes].count("upper:tag_torso") == 0  # the child's own copy is dropped
    # LEGS_RUN plays lower frame 2, where tag_torso moves to (1, 0, 5); TORSO_STAND plays upper frame 2
    frame = evaluate(scene, q3player.player_animation(scene, "LEGS_RUN", "TORSO_STAND"), 0.0)
    np.testing.assert_allclose(frame.node_world[scene.node_index("weapon")][:3, 3], _quake_to_gltf([3, 1, 8]), atol=1e-6)


def test_cfg_past_the_frames_is_a_format_error(tmp_path):
    folder = tmp_path / "p"
    write_player(folder, CFG_EXAMPLE.replace("3 1 1 10 // LEGS_RUN", "3 5 1 10 // LEGS_RUN"))
    with pytest.raises(animkit.FormatError, match="LEGS_RUN") as info:
        animkit.load(folder)
    assert info.value.line == 19


# -- the OpenArena players ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=["major", "gargoyle"])
def player(request):
    return request.param, animkit.load(_players() / request.param, weapon=_shotgun())


def test_parts_sit_on_their_tags_at_frame0(player):
    name, scene = player
    animkit.validate(scene)
    world = _rest(scene).node_world
    lower = md3.read(_players() / name / "lower.md3")
    upper = md3.read(_players() / name / "upper.md3")
    torso_at = _quake_to_gltf(lower.tag("tag_torso")[0][0])
    np.testing.assert_allclose(world[scene.node_index("upper")][:3, 3], torso_at, atol=1e-5)
    np.testing.assert_allclose(world[scene.node_index("upper")], world[scene.node_index("lower:tag_torso")], atol=1e-5)
    # the head: torso origin + torso axes @ upper's tag_head origin (CG_PositionEntityOnTag)
    up = world[scene.node_index("upper")]
    head_at = up[:3, 3] + up[:3, :3] @ upper.tag("tag_head")[0][0]
    np.testing.assert_allclose(world[scene.node_index("head")][:3, 3], head_at, atol=1e-5)
    np.testing.assert_allclose(world[scene.node_index("weapon")], world[scene.node_index("upper:tag_weapon")], atol=1e-5)


def _part_positions(scene: animkit.Scene, frame: animkit.Frame, part: str) -> np.ndarray:
    return np.concatenate([m.positions for m in frame.meshes if scene.nodes[m.node].name.startswith(part + ":")])


def test_standing_player_feet_on_floor_head_above_chest(player):
    _, scene = player
    frame = evaluate(scene, q3player.player_animation(scene, "LEGS_IDLE", "TORSO_STAND"), 0.0)
    legs = _part_positions(scene, frame, "lower")
    torso = _part_positions(scene, frame, "upper")
    head = _part_positions(scene, frame, "head")
    assert abs(legs[:, 1].min() + 24.0) < 2.0  # the player box floor is z = -24 (now y, +Y up)
    assert head[:, 1].mean() > torso[:, 1].mean() > legs[:, 1].mean()
    assert head[:, 1].min() > torso[:, 1].mean()
    assert scene.animations[0].name == "LEGS_IDLE+TORSO_STAND"


def test_legs_and_torso_play_different_clips(player):
    _, scene = player
    run = q3player.player_animation(scene, legs="LEGS_RUN", torso="TORSO_ATTACK")
    idle = q3player.player_animation(scene, legs="LEGS_IDLE", torso="TORSO_STAND")
    t = 0.15
    a, b = evaluate(scene, run, t), evaluate(scene, idle, t)
    for part in ("lower", "upper", "head"):
        moved = np.abs(_part_positions(scene, a, part) - _part_positions(scene, b, part)).max()
        assert moved > 0.5, part
    # the legs channels come from LEGS_RUN only, the torso ones from TORSO_ATTACK only
    legs_nodes = {c.node for c in scene.animation("LEGS_RUN").channels}
    torso_nodes = {c.node for c in scene.animation("TORSO_ATTACK").channels}
    assert not legs_nodes & torso_nodes
    assert {c.node for c in run.channels} == legs_nodes | torso_nodes
    assert run.extras["legs"]["name"] == "LEGS_RUN" and run.extras["torso"]["name"] == "TORSO_ATTACK"
    with pytest.raises(ValueError, match="lower"):
        q3player.player_animation(scene, legs="TORSO_ATTACK", torso="TORSO_STAND")


def test_shotgun_follows_the_torso_animation(player):
    _, scene = player
    weapon = scene.node_index("weapon")
    tag = scene.node_index("upper:tag_weapon")
    attack = q3player.player_animation(scene, "LEGS_IDLE", "TORSO_ATTACK")
    stand = q3player.player_animation(scene, "LEGS_IDLE", "TORSO_STAND")
    seen = []
    for t in (0.0, 0.1, 0.2, 0.3):
        frame = evaluate(scene, attack, t)
        np.testing.assert_allclose(frame.node_world[weapon], frame.node_world[tag], atol=1e-6)
        seen.append(_part_positions(scene, frame, "weapon"))
    assert max(np.abs(s - seen[0]).max() for s in seen[1:]) > 0.5  # the gun moves during the attack
    still = evaluate(scene, stand, 0.1)
    assert np.abs(_part_positions(scene, still, "weapon") - seen[1]).max() > 0.5


def test_player_tags_follow_q3_lerp_in_every_clip(player):
    """Default tag keys stay within 0.5 degree of R_LerpTag (gargoyle's head turns 176 degrees in one frame)."""
    name, scene = player
    parts = {p: md3.read(_players() / name / f"{p}.md3") for p in ("lower", "upper")}
    worst = 0.0
    for anim in scene.animations[1:]:
        clip = Clip(**{k: anim.extras["clip"][k] for k in ("name", "first", "loop", "fps", "reversed")},
                    count=anim.extras["clip"]["frames"], frame_s=int(1000 / anim.extras["clip"]["fps"]) / 1000)
        for tag_node in {c.node for c in anim.channels if c.path == "rotation"}:
            part, tag = scene.nodes[tag_node].name.split(":")
            origins, axes = parts[part].tag(tag)
            by_path = {c.path: anim.samplers[c.sampler] for c in anim.channels if c.node == tag_node}
            dist, angle = tag_lerp_deviation(origins, axes, clip, by_path["translation"], by_path["rotation"])
            assert dist < 1e-4
            worst = max(worst, angle)
    assert worst < 0.5


def test_player_clips_and_memory_in_info(player):
    name, scene = player
    from animkit.info import describe

    info = describe(scene)
    clips = {c["name"]: c for c in info["details"]["clips"]}
    assert len(clips) == 31
    run = clips["LEGS_RUN"]
    assert run["part"] == "legs" and run["loop"] == run["frames"]
    memory = {row["part"]: row for row in info["details"]["memory"]}
    lower = md3.read(_players() / name / "lower.md3")
    assert memory["lower"]["frames"] == lower.num_frames
    verts = lower.surfaces[0].xyz.shape[1]
    assert memory["lower"]["float32_frames_bytes"] == lower.num_frames * verts * 24
    assert memory["lower"]["file_frames_bytes"] == lower.num_frames * (56 + 112 + 8 * verts)
    assert memory["lower"]["skeleton_bytes"] < memory["lower"]["float32_frames_bytes"]


def test_skins_lod_and_texture_resolution():
    scene = animkit.load(_players() / "gargoyle", skin="red", lod=1)
    textures = {m.name: m.textures["diffuse"] for m in scene.materials}
    assert textures["head:h_headold"] == "models/players/gargoyle/red.tga"
    assert textures["upper:u_membrane"] == "models/players/gargoyle/wings-blue.tga"  # via its shader
    assert scene.meshes[0].num_vertices < animkit.load(_players() / "gargoyle").meshes[0].num_vertices
    default = animkit.load(_players() / "gargoyle")
    membrane = next(m for m in default.materials if m.name == "upper:u_membrane")
    # membranecray.tga is a shader in scripts/player_gargoyle.shader whose stage maps wings.tga
    assert membrane.extras["shader"] == "models/players/gargoyle/membranecray.tga"
    assert Path(membrane.texture_paths["diffuse"]).as_posix().endswith("models/players/gargoyle/wings.tga")
    laser = animkit.load(_shotgun())
    by = {m.name: m for m in laser.materials}
    assert by["shotgun:w_shotgun_laser"].texture_paths["diffuse"].endswith("shotgun_laser.jpg")  # .tga -> .jpg
    with pytest.raises(FileNotFoundError):
        animkit.load(_players() / "major", skin="nosuchskin")


def test_head_from_another_player():
    scene = animkit.load(_players() / "gargoyle", head=_players() / "major")
    head = next(m for m in scene.meshes if m.name == "h_head")
    assert head.num_vertices == md3.read(_players() / "major" / "head.md3").surfaces[0].xyz.shape[1]
    assert {m.textures["diffuse"] for m in scene.materials if m.name.startswith("head:")} == {
        "models/players/major/head.tga"}


def test_cli_sample_legs_torso_and_info(tmp_path, capsys):
    folder = str(_players() / "major")
    out = tmp_path / "s.npz"
    assert cli.main(["sample", folder, "--legs", "LEGS_RUN", "--torso", "TORSO_ATTACK", "--time", "0.1",
                     "-o", str(out)]) == 0
    run = dict(np.load(out))
    assert cli.main(["sample", folder, "--time", "0.1", "-o", str(out), "--force"]) == 0
    idle = dict(np.load(out))
    assert np.abs(run["mesh_0_positions"] - idle["mesh_0_positions"]).max() > 0.5
    capsys.readouterr()
    assert cli.main(["info", folder, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert {"player", "clips", "surfaces", "memory"} <= set(info["details"])
    md2 = str(corpus_dir() / "assimp" / "MD2" / "faerie.md2")
    assert cli.main(["sample", md2, "--animation", "run", "--time", "0.25", "-o", str(out), "--force"]) == 0


# -- --skin and --weapon on the command line (issue 14) -------------------------------------------------------


def test_cli_skin_and_weapon_in_info(capsys):
    folder = str(_players() / "major")
    assert cli.main(["info", folder, "--skin", "red", "--weapon", str(_shotgun()), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["details"]["player"]["skin"] == "red" and info["details"]["player"]["weapon"] == str(_shotgun())
    assert "w_shotgun" in [m["name"] for m in info["meshes"]]
    assert {m["textures"]["diffuse"] for m in info["materials"] if m["name"].startswith("lower:")} == {
        "models/players/major/lowerred.tga"}
    assert cli.main(["info", folder, "--skin", "blue"]) == 0
    text = capsys.readouterr().out
    assert "│ skin            │ blue" in text and "│ weapon          │ -" in text


@pytest.mark.parametrize(("argv", "message"), [
    (["info", "{md2}", "--skin", "red"],
     "{md2}: --skin is for Quake 3 player folders (lower/upper/head.md3 + animation.cfg); this is an .md2 file"),
    (["convert", "{md2}", "{t}/f.glb", "--skin", "red", "--weapon", "{gun}"],
     "{md2}: --skin and --weapon are for Quake 3 player folders (lower/upper/head.md3 + animation.cfg); "
     "this is an .md2 file"),
    (["sample", "{gun}", "--time", "0", "-o", "{t}/s.npz", "--weapon", "{gun}"], "this is an .md3 file"),
    (["render", "--demo", "-o", "{t}/d.png", "--skin", "red"],
     "--skin: for Quake 3 player folders; the demo character is not one"),
    (["view", "--demo", "--weapon", "{gun}"], "--weapon: for Quake 3 player folders; the demo character is not one"),
    (["info", "{major}", "--skin", "green"], "{major}: no skin 'green' (the folder has: blue, default, leth, red)"),
    (["render", "{major}", "-o", "{t}/m.png", "--weapon", "{t}/none.md3"], "--weapon {t}/none.md3: no such file"),
    (["info", "{players}", "--skin", "red"], "this is a folder without lower/upper/head.md3"),
])
def test_cli_player_options_refused_elsewhere_in_one_line(tmp_path, capsys, argv, message):
    names = {"md2": corpus_dir() / "assimp" / "MD2" / "faerie.md2", "gun": _shotgun(), "major": _players() / "major",
             "players": _players(), "t": tmp_path}
    assert cli.main([a.format(**names) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"animkit {argv[0]}: error: ") and message.format(**names) in err, err
    assert not list(tmp_path.iterdir())


def test_cli_convert_and_render_take_the_skin(gl, tmp_path, capsys):
    from PIL import Image

    folder = str(_players() / "major")
    out = tmp_path / "red" / "major.gltf"
    assert cli.main(["convert", folder, str(out), "--skin", "red", "--json"]) == 0
    files = {Path(f["path"]).name for f in json.loads(capsys.readouterr().out)["files"]}
    assert {"lowerred.png", "torsored.png"} <= files and "lower.png" not in files
    pictures = {}
    for skin in ("default", "red"):
        shot = tmp_path / f"{skin}.png"
        assert cli.main(["render", folder, "--skin", skin, "-o", str(shot), "--size", "96x96", "--quiet"]) == 0
        pictures[skin] = np.asarray(Image.open(shot)).astype(int)
    figure = np.abs(pictures["red"] - pictures["default"]).max(-1) > 24
    assert figure.mean() > 0.03  # the same figure, other colours
    red = pictures["red"][figure]
    assert np.mean(red[:, 0] > red[:, 2] + 20) > 0.5  # mostly red where they differ


def test_unknown_cfg_words_are_skipped_with_one_warning(tmp_path):
    folder = tmp_path / "p"
    write_player(folder, CFG_EXAMPLE.replace("sex m\n", "sex m\nshadow\nfootsteps squeaky\nbogus\n", 1))
    with pytest.warns(animkit.LossyConversionWarning) as record:
        scene = animkit.load(folder)
    [warning] = [w for w in record if "animation.cfg" in str(w.message)]
    assert "skipped line 3: unknown token 'shadow' (and 2 more)" in str(warning.message)
    config = scene.extras["q3_player"]["config"]
    assert config.warnings == ["line 3: unknown token 'shadow'", "line 4: bad footsteps 'squeaky'",
                               "line 5: unknown token 'bogus'"]
    write_player(tmp_path / "plain")
    plain = animkit.load(tmp_path / "plain").extras["q3_player"]["config"]
    assert config.footsteps == "normal" and [(e.name, e.first) for e in config.entries] == [
        (e.name, e.first) for e in plain.entries]  # the rest of the cfg reads as without the junk
