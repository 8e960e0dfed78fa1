"""glTF export checked by independent tools: the Khronos glTF-Validator and three.js playback.

Both run in Node from ``tests/js`` (``npm ci --prefix tests/js`` installs the pinned
``gltf-validator`` and ``three``); every test here skips with that hint when node or
the packages are missing.  Playback: three.js loads the .glb with GLTFLoader, runs
AnimationMixer at 6 times per animation and computes skinned / morphed vertex
positions on the CPU; they must equal animkit's evaluation of the *source* scene
within 1e-4 of the bounding-box diagonal.  Corpus files are checked when their
loader is registered (skipped otherwise).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.io.gltf.writer import ExportReport, write_gltf
from animkit.io.registry import detect
from animkit.scene.transforms import quat_from_axis_angle
from helpers import REPO, corpus_dir

JS = REPO / "tests" / "js"
TOLERANCE = 1e-4  # of the bounding-box diagonal
FRACTIONS = (0.0, 0.17, 0.39, 0.5, 0.73, 1.0)


def _missing(reason: str) -> None:
    """Skip, or fail where ANIMKIT_REQUIRE_JS=1 (CI, once it installs the packages)."""
    if os.environ.get("ANIMKIT_REQUIRE_JS") == "1":
        pytest.fail(reason)
    pytest.skip(reason)


def node_tools() -> str:
    """The node executable; skips when node or the npm packages of tests/js are missing."""
    exe = shutil.which("node")
    if exe is None:
        _missing("node is not installed (apt-get install nodejs npm; then npm ci --prefix tests/js)")
    for pkg in ("gltf-validator", "three"):
        if not (JS / "node_modules" / pkg / "package.json").is_file():
            _missing(f"npm package {pkg!r} missing: run `npm ci --prefix tests/js`")
    return exe


def run_node(script: str, *args: str, timeout: float = 300) -> object:
    """Run a tests/js script and parse the JSON it prints."""
    proc = subprocess.run([node_tools(), str(JS / script), *args], capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{script} failed: {proc.stderr[-2000:]}"
    return json.loads(proc.stdout)


def validate(*paths: Path) -> list[dict]:
    """The validator's summary per file: errors, warnings, infos, messages."""
    return run_node("validate.mjs", *map(str, paths))


def assert_valid(*paths: Path) -> list[dict]:
    reports = validate(*paths)
    for r in reports:
        assert (r["errors"], r["warnings"]) == (0, 0), f"{r['file']}: {r['messages'][:5]}"
    return reports


def probe_times(scene: animkit.Scene, a: int) -> list[float]:
    """6 clip times spread over animation ``a``, moved 1e-4 s off any key (float32 key times in
    the file may fall on the other side of a STEP key than the float64 ones), the last one past the end."""
    anim = scene.animations[a]
    keys = np.unique(np.concatenate([s.times for s in anim.samplers])) if anim.samplers else np.zeros(1)
    out = []
    for f in FRACTIONS:
        t = anim.duration * f + (1e-3 if f == 1.0 else 0.0)
        if f not in (0.0, 1.0) and np.min(np.abs(keys - t)) < 1e-5:
            t += 1e-4
        out.append(float(np.float32(t)))
    return out


def playback_error(source: animkit.Scene, glb: Path, report: ExportReport, max_animations: int = 40) -> dict:
    """Worst distance between three.js and animkit positions, relative to the bounding-box diagonal."""
    anims = report.animations[:max_animations]
    times = [probe_times(source, a) for a in anims]
    played = run_node("play.mjs", str(glb), json.dumps(times))
    worst, worst_node, checked = 0.0, 0.0, 0
    for g, entry in enumerate(played["animations"]):
        src_anim = anims[g] if entry["index"] is not None else None
        for frame in entry["frames"]:
            ours = animkit.evaluate(source, src_anim, frame["time"])
            expected = {mf.node: mf.positions for mf in ours.meshes}
            origins = ours.node_world[:, :3, 3]
            points = np.concatenate(list(expected.values())) if expected else origins
            diagonal = max(float(np.linalg.norm(points.max(0) - points.min(0))), 1e-12)
            for key, matrix in frame["nodes"].items():
                if int(key) < len(source.nodes):
                    m = np.asarray(matrix, np.float64).reshape(4, 4).T
                    err = np.abs(m[:3, 3] - origins[int(key)]).max() / diagonal
                    err = max(err, float(np.abs(m[:3, :3] - ours.node_world[int(key), :3, :3]).max()))
                    worst_node = max(worst_node, float(err))
            assert len(frame["meshes"]) == len(expected), "three.js and animkit see different mesh instances"
            for m in frame["meshes"]:
                node = (m["extras"].get("animkit") or {}).get("mesh_of_node", m["node"])
                got = np.asarray(m["positions"], np.float64).reshape(-1, 3)
                err = float(np.abs(got - expected[node]).max(initial=0.0)) / diagonal
                worst, checked = max(worst, err), checked + got.shape[0]
    return {"worst": worst, "worst_node": worst_node, "vertices_checked": checked,
            "animations": len(played["animations"])}


def convert(source: animkit.Scene, path: Path, origin: Path | None = None, **options: object) -> ExportReport:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return write_gltf(source, path, source=origin, **options)


# -- scenes made in code ------------------------------------------------------------------------


def skinned_strip(influences: int = 2, interpolation: str = "LINEAR", num_joints: int = 3) -> animkit.Scene:
    """A chain of ``num_joints`` joints skinning a strip of 2 x 8 vertices; each vertex takes
    its ``influences`` nearest joints (Gaussian falloff, normalised)."""
    from animkit import Animation, Channel, Mesh, Node, Sampler, Scene, Skin

    ys = np.arange(8, dtype=np.float32) * 0.5
    pos = np.array([[x, y, 0.0] for y in ys for x in (0.0, 0.4)], np.float32)
    quads = np.arange(7) * 2
    idx = np.concatenate([np.stack([quads, quads + 1, quads + 2], 1), np.stack([quads + 1, quads + 3, quads + 2], 1)])
    step = 3.5 / num_joints
    nodes = [Node("root", translation=[0.5, 0, 0]), Node("j0", 0)]
    nodes += [Node(f"j{k}", k, translation=[0, step, 0]) for k in range(1, num_joints)]
    nodes.append(Node("skin_mesh", 0, translation=[3, 0, 0], mesh=0, skin=0))
    centers = np.arange(num_joints) * step
    ibm = np.stack([np.eye(4)] * num_joints)
    ibm[:, 1, 3] = -centers
    dist = np.abs(pos[:, 1:2] - centers[None])
    joints = np.argsort(dist, axis=1, kind="stable")[:, :influences]
    w = np.exp(-np.take_along_axis(dist, joints, axis=1) ** 2 * 0.5)
    w /= w.sum(1, keepdims=True)
    times = np.array([0.0, 0.4, 0.9, 1.5])
    q = quat_from_axis_angle([0, 0, 1], np.array([0.0, 0.6, -0.3, 0.9]))
    q2 = quat_from_axis_angle([1, 0, 0], np.array([0.0, 0.5, 0.2, -0.4]))
    tangents = np.full((4, 4), 0.1) if interpolation == "CUBICSPLINE" else None
    samplers = [Sampler(times, q, interpolation, tangents, tangents), Sampler(times, q2, "STEP"),
                Sampler([0.0, 1.5], [[0.5, 0, 0], [1.0, 0.2, 0]], "LINEAR"),
                Sampler(times, [[1, 1, 1], [1.2, 1, 1], [1, 0.8, 1], [1, 1, 1]], "LINEAR")]
    channels = [Channel(0, 1, "rotation"), Channel(1, 2, "rotation"), Channel(2, 0, "translation"),
                Channel(3, 3, "scale")]
    mesh = Mesh("strip", pos, idx, normals=np.tile([0, 0, 1.0], (pos.shape[0], 1)), joints=joints, weights=w)
    return Scene(nodes, [mesh], [Skin(np.arange(1, num_joints + 1), ibm)], [Animation("bend", samplers, channels)])


def morph_cube(frames: int = 6) -> animkit.Scene:
    """A rigid, translated cube whose 8 vertices morph through ``frames`` targets with frame-lerp weights."""
    from animkit import Animation, Channel, Mesh, Node, Sampler, Scene

    base = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], np.float32)
    idx = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                    [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    rng = np.random.default_rng(3)
    targets = rng.normal(0, 0.2, (frames, 8, 3)).astype(np.float32)
    times = np.arange(frames) / 10.0
    weights = np.eye(frames)
    anims = [Animation("lerp", [Sampler(times, weights, "LINEAR")], [Channel(0, 1, "weights")]),
             Animation("frames", [Sampler(times, weights, "STEP")], [Channel(0, 1, "weights")])]
    nodes = [Node("root", rotation=quat_from_axis_angle([0, 1, 0], 0.4)), Node("cube", 0, translation=[1, 2, 3], mesh=0)]
    mesh = Mesh("cube", base, idx, morph_targets=targets, target_names=[f"frame{i}" for i in range(frames)])
    return Scene(nodes, [mesh], animations=anims)


def split_skeleton() -> animkit.Scene:
    """The skinned strip with its last joint made a root of its own: no common root in the file."""
    scene = skinned_strip(2)
    scene.nodes[3].parent = -1
    return scene


def tcb_scene() -> animkit.Scene:
    """The skinned strip whose root moves on a TCB track with ease and whose first joint turns on
    a TCB (squad) rotation track: converted through animkit.anim.tcb when it is there."""
    tcb = pytest.importorskip("animkit.anim.tcb")
    from animkit import Sampler

    scene = skinned_strip(2)
    times = np.array([0.0, 0.5, 1.1, 1.5])
    params = np.array([[0.3, 0.0, 0.2, 0.0, 0.5], [0.0, 0.4, -0.3, 0.5, 0.0], [-0.2, 0.0, 0.0, 0.0, 0.3],
                       [0.0, 0.0, 0.0, 0.2, 0.0]])
    pos = np.array([[0.5, 0, 0], [1.0, 0.3, 0], [0.7, -0.2, 0.4], [1.2, 0.1, 0]])
    ds, dd = tcb.vector_tangents(times, pos, params)
    tin, tout = tcb.per_second(times, ds, dd)
    angles = np.array([0.0, 0.8, -0.4, 0.6])
    quats = quat_from_axis_angle([0, 0, 1], angles)
    rin, rout = tcb.quat_tangents(times, quats, angles, params)
    anim = scene.animations[0]
    anim.samplers[2] = Sampler(times, pos, "TCB", tin, tout, tcb=params)
    anim.samplers[0] = Sampler(times, quats, "TCB", rin, rout, tcb=params)
    return scene


CODE_SCENES = {
    "tcb": tcb_scene,
    "split_skeleton": split_skeleton,
    "skinned": lambda: skinned_strip(2),
    "skinned_cubic": lambda: skinned_strip(3, "CUBICSPLINE"),
    "six_influences": lambda: skinned_strip(6, num_joints=7),
    "morph": morph_cube,
}


@pytest.mark.parametrize("name", sorted(CODE_SCENES))
def test_code_scenes_validate_and_play_like_animkit(tmp_path: Path, name: str) -> None:
    scene = CODE_SCENES[name]()
    animkit.validate(scene)
    glb, gltf = tmp_path / f"{name}.glb", tmp_path / f"{name}.gltf"
    report = convert(scene, glb)
    convert(scene, gltf)
    assert_valid(glb, gltf)
    result = playback_error(scene, glb, report)
    assert result["vertices_checked"] >= 6 * 8
    assert result["worst"] < TOLERANCE and result["worst_node"] < TOLERANCE, result


def test_reduced_influences_validate_and_play_with_four(tmp_path: Path) -> None:
    scene = skinned_strip(6, num_joints=7)
    report = convert(scene, tmp_path / "four.glb", max_influences=4)
    assert any("strongest 4" in line for line in report.lost)
    assert_valid(tmp_path / "four.glb")
    import pygltflib

    attrs = pygltflib.GLTF2().load(str(tmp_path / "four.glb")).meshes[0].primitives[0].attributes
    assert attrs.JOINTS_0 is not None and getattr(attrs, "JOINTS_1", None) is None


def test_demo_character_validates_and_plays(tmp_path: Path) -> None:
    pytest.importorskip("animkit.demo.character")
    scene = animkit.demo_character()
    report = convert(scene, tmp_path / "demo.glb")
    assert_valid(tmp_path / "demo.glb")
    result = playback_error(scene, tmp_path / "demo.glb", report)
    assert result["animations"] == len(scene.animations) >= 1
    assert result["worst"] < TOLERANCE, result


# -- corpus files -------------------------------------------------------------------------------

# (relative path, loader module): every animated or skinned corpus file
CORPUS = [
    ("assimp/X/BCN_Epileptic.X", "x"),
    ("assimp/X/Testwuson.X", "x"),
    ("assimp/X/anim_test.x", "x"),
    ("assimp/X/test_cube_text.x", "x"),
    ("assimp/X/test_cube_binary.x", "x"),
    ("assimp/X/test_cube_compressed.x", "x"),
    ("assimp/3DS/CameraRollAnim.3ds", "3ds"),
    ("assimp/3DS/CameraRollAnimWithChildObject.3ds", "3ds"),
    ("assimp/MD2/faerie.md2", "md2"),
    ("assimp/MD2/sydney.md2", "md2"),
    ("assimp/MD2/nonbsd/dolphin.md2", "md2"),
    ("assimp/MD2/nonbsd/flag.md2", "md2"),
    ("assimp/BVH/01_01.bvh", "bvh"),
    ("assimp/BVH/Boxing_Toes.bvh", "bvh"),
    ("assimp/MD5/nonbsd/Bob.md5mesh", "md5"),
    ("assimp/MD5/nonbsd/Bob.md5anim", "md5"),
    ("assimp/Collada/box_nested_animation.dae", "collada"),
    ("assimp/Collada/library_animation_clips.dae", "collada"),
    ("assimp/Collada/duck_nomanifest.zae", "collada"),
    ("assimp/FBX/animation_with_skeleton.fbx", "fbx"),
    ("assimp/FBX/nonbsd/2013_BINARY/multiple_animations_test.fbx", "fbx"),
    ("assimp/FBX/cubes_with_mirroring_and_pivot.fbx", "fbx"),
    ("assimp/FBX/embedded_ascii/box.FBX", "fbx"),
    ("openarena/models/players/major", "q3player"),
    ("openarena/models/players/gargoyle", "q3player"),
    ("openarena/models/weapons2/shotgun/shotgun.md3", "md3"),
]


def load_corpus(rel: str, format_name: str) -> tuple[animkit.Scene, Path]:
    """The corpus model at ``rel``, loaded through the registry (which must find it to be ``format_name``)."""
    path = corpus_dir() / rel
    if not path.exists():
        pytest.skip(f"{rel} is not in the corpus")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert detect(path).name == format_name
        return animkit.load(path), path


@pytest.mark.parametrize(("rel", "module"), CORPUS, ids=[c[0].split("/")[-1] for c in CORPUS])
def test_corpus_file_validates_and_plays_like_animkit(tmp_path: Path, rel: str, module: str) -> None:
    scene, path = load_corpus(rel, module)
    glb = tmp_path / "out.glb"
    report = convert(scene, glb, origin=path)
    assert report.animations == list(range(len(scene.animations)))
    reports = assert_valid(glb)
    assert reports[0]["info"]["animationCount"] == len(scene.animations)
    result = playback_error(scene, glb, report)  # BVH: no mesh, node world matrices only
    assert result["worst"] < TOLERANCE and result["worst_node"] < TOLERANCE, result


def test_player_converts_to_one_gltf_with_textures_beside_it(tmp_path: Path) -> None:
    scene, path = load_corpus("openarena/models/players/major", "q3player")
    out = tmp_path / "major.gltf"
    report = convert(scene, out, origin=path)
    assert_valid(out)
    written = sorted(p.name for p in tmp_path.iterdir())
    assert "major.bin" in written and any(n.endswith(".png") for n in written)
    assert not any("texture" in line for line in report.lost)
