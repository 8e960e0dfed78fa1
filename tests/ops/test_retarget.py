"""Retargeting (animkit.ops.retarget): mocap onto other skeletons, checked by numbers.

- CMU 01_01 (forward jumps) onto the demo character keeps foot contact: in every contact phase
  found on the source (ankle within 2 cm of its low and slower than 0.1 m/s, scaled to the
  target, for 0.2 s or more) the target ankle moves less than 2 cm; without the foot lock the
  same rotations slide it by more (the wrong answer, named).
- A clip retargeted onto its own skeleton gives the same world positions of every joint.
- The automatic map finds the main humanoid joints on the demo character, CMU, Biovision, Mixamo,
  and the .x skeletons of the corpus.
- A T-pose source and an A-pose target with other bone axes, built here: the same world hand
  direction at every key (a world delta on the target's own rest would be 45 degrees off).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import animkit
from animkit.anim.pose import PosePlan
from animkit.cli import main
from animkit.demo.character import build_character
from animkit.ops.footlock import contact_phases, phase_weights, planted_goals, two_bone
from animkit.ops.humanoid import MAIN_ROLES, auto_joint_map, humanoid_roles, name_words
from animkit.ops.retarget import floor_height, leg_length, retarget
from animkit.scene.model import Animation, Channel, Node, Sampler, Scene
from animkit.scene.transforms import quat_conjugate, quat_from_axis_angle, quat_mul, quat_rotate
from helpers import corpus_dir

CM = 0.01


@pytest.fixture(scope="module")
def cmu() -> Scene:
    return animkit.load(corpus_dir() / "assimp" / "BVH" / "01_01.bvh")


@pytest.fixture(scope="module")
def demo() -> Scene:
    return build_character()


def world_positions(scene: Scene, animation: Animation, times: np.ndarray) -> np.ndarray:
    """(T, N, 3) world position of every node."""
    plan = PosePlan(scene, animation)
    return plan.world(plan.sample(times))[..., :3, 3]


# -- the automatic map ---------------------------------------------------------------------------

DEMO_ROLES = {
    "Hips": "pelvis", "Spine": "spine", "Chest": "chest", "Neck": "neck", "Head": "head",
    "LeftUpperLeg": "thigh_l", "LeftLowerLeg": "shin_l", "LeftFoot": "foot_l",
    "LeftShoulder": "shoulder_l", "LeftUpperArm": "upper_arm_l", "LeftLowerArm": "forearm_l", "LeftHand": "hand_l",
    "RightUpperLeg": "thigh_r", "RightLowerLeg": "shin_r", "RightFoot": "foot_r",
    "RightShoulder": "shoulder_r", "RightUpperArm": "upper_arm_r", "RightLowerArm": "forearm_r", "RightHand": "hand_r",
}
CMU_ROLES = {
    "Hips": "Hips", "Spine": "LowerBack", "Chest": "Spine1", "Neck": "Neck", "Head": "Head",
    "LeftUpperLeg": "LeftUpLeg", "LeftLowerLeg": "LeftLeg", "LeftFoot": "LeftFoot", "LeftToes": "LeftToeBase",
    "LeftShoulder": "LeftShoulder", "LeftUpperArm": "LeftArm", "LeftLowerArm": "LeftForeArm", "LeftHand": "LeftHand",
    "RightUpperLeg": "RightUpLeg", "RightLowerLeg": "RightLeg", "RightFoot": "RightFoot", "RightToes": "RightToeBase",
    "RightShoulder": "RightShoulder", "RightUpperArm": "RightArm", "RightLowerArm": "RightForeArm",
    "RightHand": "RightHand",
}


def role_names(scene: Scene) -> dict[str, str]:
    return {role: scene.nodes[i].name for role, i in humanoid_roles(scene).items()}


def test_automatic_map_on_the_demo_character_and_cmu(demo: Scene, cmu: Scene) -> None:
    assert role_names(demo) == DEMO_ROLES  # all 19 joints, every main role
    assert role_names(cmu) == CMU_ROLES  # 21 of CMU's 38 nodes: LHipJoint, Neck1, fingers ... stay out
    assert set(MAIN_ROLES) <= set(DEMO_ROLES) and set(MAIN_ROLES) <= set(CMU_ROLES)
    pairs = auto_joint_map(cmu, demo)
    assert pairs == {DEMO_ROLES[r]: CMU_ROLES[r] for r in DEMO_ROLES}  # demo has no toes: 19 pairs


@pytest.mark.parametrize(("name", "words"), [
    ("mixamorig:LeftForeArm", ("Left", "forearm")), ("LHipJoint", ("Left", "hipjoint")),
    ("B_Hip_Left", ("Left", "hip")), ("upper_arm_l", ("Left", "upperarm")), ("Bip01 R Thigh", ("Right", "thigh")),
    ("HindLeg_R_02", ("Right", "hindleg02")), ("Spine1", (None, "spine1")), ("EndSite_LeftToeBase", ("Left", "endsitetoebase")),
])
def test_name_words(name: str, words: tuple) -> None:
    assert name_words(name) == words


def test_automatic_map_on_biovision_and_x_skeletons() -> None:
    corpus = corpus_dir() / "assimp"
    boxing = role_names(animkit.load(corpus / "BVH" / "Boxing_Toes.bvh"))
    # Biovision names: LeftShoulder is the upper arm there, LeftCollar the clavicle
    assert {k: boxing[k] for k in ("Hips", "Spine", "Chest", "LeftShoulder", "LeftUpperArm", "LeftLowerArm",
                                   "LeftHand", "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes")} == {
        "Hips": "Hips", "Spine": "Ab", "Chest": "Chest", "LeftShoulder": "LeftCollar", "LeftUpperArm": "LeftShoulder",
        "LeftLowerArm": "LeftElbow", "LeftHand": "LeftWrist", "RightUpperLeg": "RightHip", "RightLowerLeg": "RightKnee",
        "RightFoot": "RightAnkle", "RightToes": "RightToes"}
    assert set(MAIN_ROLES) <= set(boxing)
    bcn = role_names(animkit.load(corpus / "X" / "BCN_Epileptic.X"))
    assert bcn["Hips"] == "B_Root_Pelvis_L"  # above both the legs and the spine (the mesh node "Head" is no joint)
    assert [bcn["Left" + p] for p in ("UpperLeg", "LowerLeg", "Foot", "Toes", "UpperArm", "LowerArm", "Hand")] == [
        "B_Hip_Left", "B_Knee_Left", "B_Ankle_Left", "B_Toe_Left", "B_UpperArm_Left", "B_ForeArm_Left", "B_Hand_Left"]
    assert (bcn["Chest"], bcn["Neck"], "Head" in bcn) == ("B_Spine4", "B_Neck", False)
    wuson = role_names(animkit.load(corpus / "X" / "Testwuson.X"))  # a quadruped: hind legs are legs
    assert [wuson["Right" + p] for p in ("UpperLeg", "LowerLeg", "Foot", "UpperArm", "Hand")] == [
        "HindLeg_R_01", "HindLeg_R_02", "HindLeg_R_03", "ForeLeg_R_02", "ForeLeg_R_04"]
    assert (wuson["Hips"], wuson["Neck"]) == ("Root", "Neck")


def test_mixamo_names_map_onto_cmu(cmu: Scene) -> None:
    mixamo = Scene(nodes=[Node(name="mixamorig:" + n.name.replace("LowerBack", "Spine0"), parent=n.parent,
                               translation=n.translation) for n in cmu.nodes])
    roles = role_names(mixamo)
    assert {r: roles[r] for r in MAIN_ROLES} == {r: "mixamorig:" + CMU_ROLES[r].replace("LowerBack", "Spine0")
                                                 for r in MAIN_ROLES}
    pairs = auto_joint_map(cmu, mixamo)
    assert pairs["mixamorig:LeftForeArm"] == "LeftForeArm" and pairs["mixamorig:Spine0"] == "LowerBack"
    assert len(pairs) == 21  # roles only: no name is equal across the two


# -- the same skeleton: the same pose -------------------------------------------------------------


def test_retarget_onto_its_own_skeleton_is_the_same_pose(cmu: Scene, demo: Scene) -> None:
    clip = retarget(cmu, None, cmu)
    assert len(clip.extras["retarget"]["joint_map"]) == 38  # roles, then every equal name
    assert clip.extras["retarget"]["scale"] == 1.0 and clip.extras["retarget"]["contact_phases"]["LeftFoot"] > 5
    times = np.linspace(0.0, cmu.animations[0].duration, 301) + 0.003  # between keys too
    error = np.abs(world_positions(cmu, cmu.animations[0], times) - world_positions(cmu, clip, times)).max()
    assert error < 1e-5  # measured 3.2e-7 (CMU units, the body is about 30 tall; float32 keys)
    walk = retarget(demo, "walk", demo)
    times = np.linspace(0.0, 1.0, 97)
    assert np.abs(world_positions(demo, demo.animations[0], times) - world_positions(demo, walk, times)).max() < 1e-5


# -- CMU onto the demo character ------------------------------------------------------------------


def source_contacts(times: np.ndarray, ankle: np.ndarray) -> list[tuple[int, int]]:
    """Contact phases of a scaled source ankle (K, 3) in metres: low (2 cm), slow (0.1 m/s), 0.2 s or more."""
    speed = np.linalg.norm(np.gradient(ankle, times, axis=0), axis=1)
    planted = (ankle[:, 1] < np.percentile(ankle[:, 1], 2) + 2 * CM) & (speed < 0.1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], planted.astype(int), [0]])))
    return [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if times[b - 1] - times[a] >= 0.2]


def slide(track: np.ndarray, a: int, b: int) -> float:
    """Largest horizontal distance of a (K, 3) track from where it was at key a, over keys [a, b)."""
    return float(np.linalg.norm((track[a:b] - track[a])[:, [0, 2]], axis=1).max())


def test_cmu_jumps_onto_the_demo_character_keep_foot_contact(cmu: Scene, demo: Scene) -> None:
    clip = retarget(cmu, None, demo)
    info = clip.extras["retarget"]
    assert info["scale"] == pytest.approx(0.86 / 16.591, rel=1e-4)  # straight-leg hip heights: 0.86 m, 16.59 units
    times = cmu.animations[0].samplers[0].times
    np.testing.assert_array_equal(clip.samplers[0].times, times)  # the mocap's own 2752 keys
    source = world_positions(cmu, cmu.animations[0], times) * info["scale"]
    target = world_positions(demo, clip, times)
    unlocked = world_positions(demo, retarget(cmu, None, demo, foot_lock=False), times)
    worst, worst_unlocked, phases = 0.0, 0.0, 0
    for src_name, tgt_name in (("LeftFoot", "foot_l"), ("RightFoot", "foot_r")):
        s, t = source[:, cmu.node_index(src_name)], target[:, demo.node_index(tgt_name)]
        u = unlocked[:, demo.node_index(tgt_name)]
        for a, b in source_contacts(times, s):
            phases += 1
            worst = max(worst, slide(t, a, b))
            worst_unlocked = max(worst_unlocked, slide(u, a, b))
            assert slide(t, a, b) <= slide(s, a, b) + 0.1 * CM  # the target moves as the mocap foot does
            assert np.abs(t[a:b, 1] - s[a:b, 1]).max() < 0.1 * CM  # at the mocap's ankle height (about 0.095 m)
    plan = PosePlan(demo, clip)
    world = plan.world(plan.sample(times))
    forward = world[:, demo.node_index("pelvis"), :3, 2]
    for side in "lr":  # knees never past straight: each knee in front of its hip-ankle line
        hip, knee, ankle = (world[:, demo.node_index(f"{j}_{side}"), :3, 3] for j in ("thigh", "shin", "foot"))
        line = (ankle - hip) / np.linalg.norm(ankle - hip, axis=1, keepdims=True)
        bend = (knee - hip) - np.sum((knee - hip) * line, axis=1, keepdims=True) * line
        front = np.sum(bend * forward, axis=1)
        assert front.min() > -1e-9  # straight at most, where the mocap leg is straight (its key 0 T-pose ...)
    assert phases >= 20  # measured 27 (13 left, 14 right), together 0.31 of the clip per foot
    assert worst < 2 * CM  # measured 1.51 cm, all of it the mocap's own ankle motion
    assert worst_unlocked > 3 * CM  # rotations alone: 4.5 cm (the demo's longer thigh, hips further back)


def test_contact_phases_ramps_and_goals() -> None:
    times = np.arange(200) / 100.0
    ankle = np.zeros((200, 3))
    ankle[:, 2] = np.where(times < 0.5, 0.0, np.where(times < 1.0, 2.0 * (times - 0.5), 1.0))  # walk 1 m in 0.5 s
    ankle[:, 1] = 0.1 + np.where((times > 0.5) & (times < 1.0), 0.2, 0.0)
    phases = contact_phases(times, ankle, floor=0.0, leg=1.0)
    assert phases == [(0, 50), (101, 200)]  # keys 50 and 100 move already (central differences)
    w = phase_weights(times, phases, ramp=0.15)
    assert w[:50, 0].min() == 1.0 and w[70, 0] == 0.0 and w[58, 0] == pytest.approx(0.352, abs=1e-3)  # 0.09 s out
    assert np.all(w.sum(axis=1) <= 1.0 + 1e-12)
    unlocked = ankle + np.array([0.0, 0.01, 0.05]) * times[:, None]  # a slide of 5 cm/s and a rise of 1 cm/s
    goals = planted_goals(unlocked, ankle, phases, w)
    np.testing.assert_allclose(goals[:50], ankle[:50] + [0.0, 0.0, 0.05 * times[:50].mean()])  # no vertical offset
    np.testing.assert_allclose(goals[70:86], unlocked[70:86])  # between the two phases and their ramps: left alone


def test_two_bone_puts_the_ankle_on_the_goal_and_keeps_the_bones() -> None:
    rng = np.random.default_rng(7)
    hip = rng.normal(size=(500, 3))
    knee = hip + 0.45 * (v := rng.normal(size=(500, 3))) / np.linalg.norm(v, axis=1, keepdims=True)
    ankle = knee + 0.4 * (v := rng.normal(size=(500, 3))) / np.linalg.norm(v, axis=1, keepdims=True)
    goal = hip + rng.uniform(0.1, 0.84, (500, 1)) * (v := rng.normal(size=(500, 3))) / np.linalg.norm(v, axis=1,
                                                                                                  keepdims=True)
    d1, d2 = two_bone(hip, knee, ankle, goal, np.tile([0.0, 0.0, 1.0], (500, 1)))
    knee2 = hip + quat_rotate(d1, knee - hip)
    ankle2 = knee2 + quat_rotate(quat_mul(d2, d1), ankle - knee)
    np.testing.assert_allclose(ankle2, goal, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(knee2 - hip, axis=1), 0.45, atol=1e-12)

    def side(k: np.ndarray, a: np.ndarray) -> np.ndarray:  # the knee's offset from the hip-ankle line
        line = (a - hip) / np.linalg.norm(a - hip, axis=1, keepdims=True)
        return (k - hip) - np.sum((k - hip) * line, axis=1, keepdims=True) * line

    assert np.all(np.sum(side(knee2, ankle2) * side(knee, ankle), axis=1) > 0)  # no knee flips over
    far = hip + np.array([0.0, -2.0, 0.0])  # out of reach: the leg straightens towards it
    d1, d2 = two_bone(hip, knee, ankle, far, np.tile([0.0, 0.0, 1.0], (500, 1)))
    ankle2 = hip + quat_rotate(d1, knee - hip) + quat_rotate(quat_mul(d2, d1), ankle - knee)
    np.testing.assert_allclose(ankle2, hip + np.array([0.0, -0.85, 0.0]), atol=1e-6)


# -- T-pose onto A-pose, other bone axes ----------------------------------------------------------

#: name, parent, world rest position (metres); a T-pose with the arms along +-X
T_POSE = [
    ("Hips", None, (0.0, 1.0, 0.0)), ("Spine", "Hips", (0.0, 1.1, 0.0)), ("Spine1", "Spine", (0.0, 1.3, 0.0)),
    ("Neck", "Spine1", (0.0, 1.5, 0.0)), ("Head", "Neck", (0.0, 1.6, 0.0)),
]
for _s, _x in (("Left", 1.0), ("Right", -1.0)):
    T_POSE += [
        (f"{_s}Shoulder", "Spine1", (0.05 * _x, 1.45, 0.0)), (f"{_s}Arm", f"{_s}Shoulder", (0.18 * _x, 1.45, 0.0)),
        (f"{_s}ForeArm", f"{_s}Arm", (0.46 * _x, 1.45, 0.0)), (f"{_s}Hand", f"{_s}ForeArm", (0.72 * _x, 1.45, 0.0)),
        (f"{_s}HandTip", f"{_s}Hand", (0.90 * _x, 1.45, 0.0)),
        (f"{_s}UpLeg", "Hips", (0.1 * _x, 0.95, 0.0)), (f"{_s}Leg", f"{_s}UpLeg", (0.1 * _x, 0.5, 0.0)),
        (f"{_s}Foot", f"{_s}Leg", (0.1 * _x, 0.08, 0.0)), (f"{_s}ToeBase", f"{_s}Foot", (0.1 * _x, 0.0, 0.12)),
    ]
DEMO_NAMES = {"Hips": "pelvis", "Spine": "spine", "Spine1": "chest", "Neck": "neck", "Head": "head", "Shoulder": "shoulder",
              "Arm": "upper_arm", "ForeArm": "forearm", "Hand": "hand", "HandTip": "hand_tip", "UpLeg": "thigh",
              "Leg": "shin", "Foot": "foot", "ToeBase": "toe"}


def demo_name(name: str) -> str:
    for side, suffix in (("Left", "_l"), ("Right", "_r")):
        if name.startswith(side):
            return DEMO_NAMES[name[len(side):]] + suffix
    return DEMO_NAMES[name]


def skeleton(table: list, axes: np.ndarray | None = None, names=lambda n: n) -> Scene:
    """Nodes from world rest positions; ``axes`` (N, 4) world rest rotations (the bone axes), identity if None."""
    index = {name: i for i, (name, _, _) in enumerate(table)}
    world = np.tile([0.0, 0.0, 0.0, 1.0], (len(table), 1)) if axes is None else axes
    nodes = []
    for i, (name, parent, pos) in enumerate(table):
        p = -1 if parent is None else index[parent]
        above_r = world[p] if p >= 0 else np.array([0.0, 0.0, 0.0, 1.0])
        offset = np.asarray(pos) - (np.asarray(table[p][2]) if p >= 0 else 0.0)
        nodes.append(Node(name=names(name), parent=p, translation=quat_rotate(quat_conjugate(above_r), offset),
                          rotation=quat_mul(quat_conjugate(above_r), world[i])))
    return Scene(nodes=nodes)


def a_pose(degrees: float = 45.0) -> list:
    """The T-pose table with each arm turned down by ``degrees`` about the shoulder joint (+-Z)."""
    out = []
    for name, parent, pos in T_POSE:
        pos = np.asarray(pos, float)
        side = 1.0 if name.startswith("Left") else -1.0
        if any(k in name for k in ("ForeArm", "Hand")):
            pivot = np.array([0.18 * side, 1.45, 0.0])
            q = quat_from_axis_angle(np.array([0.0, 0.0, side]), -np.radians(degrees))
            pos = pivot + quat_rotate(q, pos - pivot)
        out.append((name, parent, tuple(pos)))
    return out


def swinging_clip(scene: Scene, keys: int = 41) -> Animation:
    """Arms, legs and spine turning about several axes (the source rest rotations are identity)."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, keys)
    clip = Animation(name="swing")
    for i, node in enumerate(scene.nodes):
        if node.name.endswith(("Tip", "ToeBase")):
            continue
        axis = rng.normal(size=3)
        angle = rng.uniform(0.3, 1.2) * np.sin(2 * np.pi * t / 2.0 + rng.uniform(0, 6.28))
        clip.samplers.append(Sampler(t, quat_mul(node.rotation, quat_from_axis_angle(axis, angle)), "LINEAR"))
        clip.channels.append(Channel(len(clip.samplers) - 1, i, "rotation"))
    return clip


def bone_direction(scene: Scene, animation: Animation, times: np.ndarray, start: str, end: str) -> np.ndarray:
    p = world_positions(scene, animation, times)
    d = p[:, scene.node_index(end)] - p[:, scene.node_index(start)]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_t_pose_onto_a_pose_with_other_bone_axes_gives_the_same_hand_direction() -> None:
    source = skeleton(T_POSE)
    source.animations = [swinging_clip(source)]
    axes = quat_from_axis_angle(np.random.default_rng(5).normal(size=(len(T_POSE), 3)),
                                np.random.default_rng(6).uniform(-3, 3, len(T_POSE)))
    target = skeleton(a_pose(45.0), axes, demo_name)  # other names, A-pose arms, every bone on another axis
    clip = retarget(source, None, target)
    assert len(clip.extras["retarget"]["joint_map"]) == 21  # the roles; the hand tips stay unmapped (rigid)
    times = np.linspace(0.0, 2.0, 81)
    for side, s in (("Left", "_l"), ("Right", "_r")):
        want = bone_direction(source, source.animations[0], times, f"{side}Hand", f"{side}HandTip")
        got = bone_direction(target, clip, times, f"hand{s}", f"hand_tip{s}")
        angle = np.arccos(np.clip(np.sum(want * got, axis=1), -1, 1))
        assert angle.max() < 1e-5  # measured below 1e-6 rad (float32 keys)
        forearm = bone_direction(target, clip, times, f"forearm{s}", f"hand{s}")
        np.testing.assert_allclose(forearm, bone_direction(source, source.animations[0], times, f"{side}ForeArm",
                                                           f"{side}Hand"), atol=1e-5)
    # the wrong answer: the source's world delta applied to the target's own (A-pose) rest hand
    delta_rest = bone_direction(target, Animation(), np.zeros(1), "hand_l", "hand_tip_l")[0]
    rest = bone_direction(source, Animation(), np.zeros(1), "LeftHand", "LeftHandTip")[0]
    assert np.degrees(np.arccos(delta_rest @ rest)) == pytest.approx(45.0, abs=1e-9)


# -- options and errors ---------------------------------------------------------------------------


def test_joint_map_overrides_fps_and_errors(cmu: Scene, demo: Scene) -> None:
    clip = retarget(cmu, None, demo, {"hand_l": None, "neck": "Neck1"}, fps=30.0)
    pairs = clip.extras["retarget"]["joint_map"]
    assert "hand_l" not in pairs and pairs["neck"] == "Neck1" and len(pairs) == 18
    times = clip.samplers[0].times
    assert times.shape == (689,) and times[-1] == pytest.approx(cmu.animations[0].duration)
    np.testing.assert_allclose(np.diff(times)[:-1], 1 / 30.0)
    assert {s.interpolation for s in clip.samplers} == {"LINEAR"}
    assert [demo.nodes[c.node].name for c in clip.channels if c.path == "translation"] == ["pelvis"]
    only = retarget(cmu, None, demo, {"pelvis": "Hips"}, auto_map=False)
    assert len(only.channels) == 2 and only.extras["retarget"]["scale"] == pytest.approx(0.86 / 16.591, rel=1e-4)
    with pytest.raises(KeyError, match="no joint named 'nope'"):
        retarget(cmu, None, demo, {"nope": "Hips"})
    with pytest.raises(KeyError, match="source has no joint named 'Tail'"):
        retarget(cmu, None, demo, {"pelvis": "Tail"})
    with pytest.raises(ValueError, match="no joint of the target is mapped"):
        retarget(cmu, None, demo, auto_map=False)


def test_floors_and_leg_lengths(cmu: Scene, demo: Scene) -> None:
    assert floor_height(cmu) == 0.0 and floor_height(demo) == pytest.approx(0.0, abs=1e-6)
    assert leg_length(demo) == pytest.approx(0.03 + 0.42 + 0.41)
    assert leg_length(cmu) == pytest.approx((16.440 + 16.741) / 2, abs=1e-3)  # the legs differ by 3 mm
    bcn = animkit.load(corpus_dir() / "assimp" / "X" / "BCN_Epileptic.X")
    assert floor_height(bcn) == pytest.approx(-1.024, abs=1e-3)  # its feet stand about 1 m below the origin


# -- the command line -----------------------------------------------------------------------------


def validator_reports(path: Path) -> list[dict] | None:
    """The Khronos validator's report when node and tests/js are installed, else None."""
    import shutil

    from test_gltf_js import JS, validate

    if shutil.which("node") is None or not (JS / "node_modules" / "gltf-validator" / "package.json").is_file():
        return None
    return validate(path)


@pytest.mark.extra("gltf")
def test_cli_writes_the_demo_character_with_the_clip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bvh = corpus_dir() / "assimp" / "BVH" / "01_01.bvh"
    out = tmp_path / "jumps.glb"
    mapping = tmp_path / "map.json"
    mapping.write_text(json.dumps({"hand_l": None}))
    assert main(["retarget", str(bvh), "--demo", str(out), "--fps", "30", "--map", str(mapping)]) == 0
    assert "18 joints mapped" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jumps.glb", "map.json"]  # no temporary file left
    back = animkit.load(out)
    clip = back.animations[0]
    assert (len(back.animations), len(clip.channels), clip.samplers[0].num_keys) == (1, 19, 689)
    assert clip.duration == pytest.approx(22.925, abs=1e-3)
    assert back.skins[0].num_joints == 19 and back.meshes[0].num_vertices > 1000
    reports = validator_reports(out)
    if reports is not None:
        assert (reports[0]["errors"], reports[0]["warnings"]) == (0, 0), reports[0]["messages"][:5]


def test_cli_refuses_to_overwrite_and_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    bvh = corpus_dir() / "assimp" / "BVH" / "01_01.bvh"
    out = tmp_path / "o.glb"
    out.write_bytes(b"keep me")
    cases = [
        ([str(bvh), "--demo", str(out)], "--force"),
        ([str(bvh), str(tmp_path / "t.x"), str(tmp_path / "n.glb")], "no such file"),
        ([str(bvh), "--demo", str(tmp_path / "n.gltf")], "must end in .glb"),
        ([str(bvh), str(tmp_path / "n.glb")], "MOCAP TARGET OUT"),
        ([str(bvh), "--demo", str(tmp_path / "n.glb"), "--fps", "0"], "--fps must be positive"),
        ([str(bvh), "--demo", str(tmp_path / "n.glb"), "--map", str(bvh)], "not JSON"),
    ]
    for argv, needle in cases:
        assert main(["retarget", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("animkit retarget: error:") and needle in err, err
    assert out.read_bytes() == b"keep me"

    def broken_save(scene: Scene, path: Path) -> None:
        Path(path).write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(animkit, "save", broken_save)
    assert main(["retarget", str(bvh), "--demo", str(out), "--force", "--fps", "10"]) == 2
    assert "disk full" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me" and sorted(p.name for p in tmp_path.iterdir()) == ["o.glb"]
