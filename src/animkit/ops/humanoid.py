"""Humanoid joint roles found from joint names and the hierarchy, for retargeting.

A *role* is a body part in Unity's ``HumanBodyBones`` words (``Hips``, ``LeftUpperArm``,
``RightFoot`` ...).  ``humanoid_roles(scene)`` finds the joint of each role it can:

- limbs by name: a name is split into words (``mixamorig:LeftForeArm`` -> left, fore, arm;
  ``B_Hip_Left`` -> b, hip, left; ``upper_arm_l`` -> upper, arm, l), a side word (left / l,
  right / r) is taken out and the rest is looked up in ``LIMB_WORDS``: CMU BVH (LeftUpLeg,
  LeftLeg, LeftFoot, LeftToeBase, LeftShoulder, LeftArm, LeftForeArm, LeftHand), Mixamo (the same
  names behind ``mixamorig:``), Biovision (LeftCollar, LeftShoulder = upper arm, LeftElbow,
  LeftWrist, LeftHip, LeftKnee, LeftAnkle, LeftToes), the demo character (thigh_l, shin_l,
  foot_l, shoulder_l, upper_arm_l, forearm_l, hand_l), 3ds Max biped (Bip01 L Thigh, Calf,
  Clavicle, UpperArm, Forearm), .x skeletons (BCN: B_Hip_Left, B_Knee_Left, B_Ankle_Left,
  B_Toe_Left, B_Clavicle_Left, B_UpperArm_Left, B_ForeArm_Left, B_Hand_Left; Testwuson's
  quadruped: HindLeg_L_01..04 as the leg, ForeLeg_L_01..04 as the arm);
- the trunk from the hierarchy, so that any number of spine joints works: ``Hips`` is the
  lowest common ancestor of the two upper legs and the neck (or a joint named hips / pelvis when
  there are no legs), ``Chest`` the common ancestor of the two upper arms, ``Spine`` the joint
  after the hips on the way to the chest, ``Neck`` the first joint named neck below the chest
  (else the joint after the chest on the way to the head), ``Head`` the first named head.

Only joints are candidates: skin joints and their ancestors when the scene has skins, else
every node without a mesh.  Each limb chain must descend (lower leg below upper leg ...); a
role that breaks its chain is left out.  ``auto_joint_map(source, target)`` pairs the roles
found in both skeletons and then joints that have the same name in both.
"""

from __future__ import annotations

import re

import numpy as np

from animkit.scene.model import Scene

SIDES = ("Left", "Right")
TRUNK = ("Hips", "Spine", "Chest", "Neck", "Head")
#: limb part -> the name words that mean it, best first (a name matches when its words, side
#: words and prefixes taken out, join to one of these)
LIMB_WORDS: dict[str, tuple[str, ...]] = {
    "UpperLeg": ("upleg", "upperleg", "thigh", "hip", "femur", "hindleg01"),
    "LowerLeg": ("leg", "lowerleg", "shin", "calf", "knee", "hindleg02"),
    "Foot": ("foot", "ankle", "hindleg03"),
    "Toes": ("toebase", "toes", "toe", "toe0", "ball", "hindleg04"),
    "UpperArm": ("arm", "upperarm", "shoulder", "humerus", "foreleg02"),
    "LowerArm": ("forearm", "lowerarm", "elbow", "foreleg03"),
    "Hand": ("hand", "wrist", "foreleg04"),
    "Shoulder": ("shoulder", "clavicle", "collar", "foreleg01"),  # after UpperArm: takes what is left
}
LEG = ("UpperLeg", "LowerLeg", "Foot", "Toes")
ARM = ("Shoulder", "UpperArm", "LowerArm", "Hand")
#: every role, trunk first, then the left and right legs and arms
ROLES: tuple[str, ...] = TRUNK + tuple(s + p for s in SIDES for p in LEG + ARM)
#: the roles a humanoid retarget needs to look right (Unity's required bones)
MAIN_ROLES: tuple[str, ...] = ("Hips", "Spine", "Head") + tuple(
    s + p for s in SIDES for p in ("UpperLeg", "LowerLeg", "Foot", "UpperArm", "LowerArm", "Hand"))

_WORDS = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_SIDE_WORDS = {"left": "Left", "l": "Left", "lft": "Left", "right": "Right", "r": "Right", "rt": "Right", "rgt": "Right"}
_PREFIX_WORDS = frozenset({"b", "bip", "bn", "def", "mixamorig", "jnt"})
_NECK = re.compile(r"neck\d*")


def name_words(name: str) -> tuple[str | None, str]:
    """(side or None, key) of a joint name: ``"mixamorig:LeftForeArm"`` -> ("Left", "forearm").

    The namespace (text up to ``:`` or ``|``), a leading ``Bip01`` and prefix words (b, def ...)
    are dropped; a name with both side words has no side.
    """
    words = [w.lower() for w in _WORDS.findall(re.sub(r"^.*[:|]", "", name))]
    if len(words) > 1 and words[0] == "bip" and words[1].isdigit():
        words = words[2:]
    sides = {_SIDE_WORDS[w] for w in words if w in _SIDE_WORDS}
    key = "".join(w for w in words if w not in _SIDE_WORDS and w not in _PREFIX_WORDS)
    return (sides.pop() if len(sides) == 1 else None), key


def joint_candidates(scene: Scene) -> np.ndarray:
    """(N,) bool: nodes that may be joints (skin joints and their ancestors; else nodes without a mesh)."""
    n = len(scene.nodes)
    ok = np.zeros(n, bool)
    if scene.skins:
        parents = scene.parents
        for skin in scene.skins:
            for j in skin.joints:
                while j >= 0 and not ok[j]:
                    ok[j] = True
                    j = parents[j]
    else:
        ok[:] = True
    ok &= np.array([node.mesh is None for node in scene.nodes], bool)
    return ok


def ancestors(parents: np.ndarray, i: int) -> list[int]:
    """``i`` and its ancestors, ``i`` first."""
    out = []
    while i >= 0:
        out.append(int(i))
        i = int(parents[i])
    return out


def common_ancestor(parents: np.ndarray, nodes: list[int]) -> int | None:
    """The deepest node that is ``nodes``' common ancestor (a node is its own ancestor), or None."""
    if not nodes:
        return None
    shared = ancestors(parents, nodes[0])
    for i in nodes[1:]:
        above = set(ancestors(parents, i))
        shared = [a for a in shared if a in above]
    return shared[0] if shared else None


def _limbs(scene: Scene, ok: np.ndarray, depth: np.ndarray) -> dict[str, int]:
    """Limb roles by name: each role takes its best-ranked free candidate (ties: the shallowest)."""
    words = [name_words(node.name) if ok[i] else (None, "") for i, node in enumerate(scene.nodes)]
    found: dict[str, int] = {}
    for side in SIDES:
        taken: set[int] = set()
        for part, keys in LIMB_WORDS.items():
            ranked = [(keys.index(k), int(depth[i]), i) for i, (s, k) in enumerate(words)
                      if s == side and k in keys and i not in taken]
            if ranked:
                found[side + part] = min(ranked)[2]
                taken.add(found[side + part])
    return found


def _chains_descend(found: dict[str, int], parents: np.ndarray) -> dict[str, int]:
    """Drop each limb role that is not below the one before it in its chain (and the rest of the chain)."""
    for side in SIDES:
        for chain in (LEG, ARM[1:]):
            above = None
            for k, part in enumerate(chain):
                role = side + part
                if role not in found:
                    continue
                if above is not None and above not in ancestors(parents, found[role])[1:]:
                    for later in chain[k:]:
                        found.pop(side + later, None)
                    break
                above = found[role]
        shoulder, upper = found.get(side + "Shoulder"), found.get(side + "UpperArm")
        if shoulder is not None and (upper is None or shoulder not in ancestors(parents, upper)[1:]):
            del found[side + "Shoulder"]
    return found


def _first_named(scene: Scene, ok: np.ndarray, depth: np.ndarray, pattern: re.Pattern[str], below: int | None,
                 parents: np.ndarray) -> int | None:
    """The shallowest candidate whose key matches ``pattern`` (below ``below`` when given)."""
    hits = [(int(depth[i]), i) for i, node in enumerate(scene.nodes)
            if ok[i] and pattern.fullmatch(name_words(node.name)[1])
            and (below is None or below in ancestors(parents, i)[1:])]
    return min(hits)[1] if hits else None


def _step_towards(parents: np.ndarray, top: int, bottom: int) -> int | None:
    """The child of ``top`` on the way down to ``bottom`` (None when bottom is not below top)."""
    path = ancestors(parents, bottom)
    return path[path.index(top) - 1] if top in path[1:] else None


def _trunk(scene: Scene, ok: np.ndarray, depth: np.ndarray, found: dict[str, int]) -> dict[str, int]:
    """Hips, Spine, Chest, Neck, Head from the hierarchy and a few names."""
    parents = scene.parents
    arms = [found[s + "UpperArm"] for s in SIDES if s + "UpperArm" in found]
    chest = common_ancestor(parents, arms) if len(arms) == 2 else None
    neck = _first_named(scene, ok, depth, _NECK, chest, parents)
    head = _first_named(scene, ok, depth, re.compile("head"), chest, parents)
    legs = [found[s + "UpperLeg"] for s in SIDES if s + "UpperLeg" in found]
    top = [x for x in (neck, head, chest) if x is not None][:1]
    hips = common_ancestor(parents, legs + top) if len(legs) == 2 else None
    if hips is None:
        hips = _first_named(scene, ok, depth, re.compile("hips?|pelvis"), None, parents)
    if chest is not None and neck is None and head is not None:
        neck = _step_towards(parents, chest, head)
        neck = None if neck == head else neck
    trunk = {"Hips": hips, "Chest": chest, "Neck": neck, "Head": head}
    if hips is not None and chest is not None:
        spine = _step_towards(parents, hips, chest)
        trunk["Spine"] = None if spine == chest else spine
        if spine is None:  # the chest is not above the hips: a broken trunk
            trunk["Chest"] = None
    return {role: i for role, i in trunk.items() if i is not None and ok[i]}


def humanoid_roles(scene: Scene) -> dict[str, int]:
    """Role name (see ``ROLES``) -> node index for every role found in ``scene``'s skeleton."""
    ok = joint_candidates(scene)
    parents = scene.parents
    depth = np.array([len(ancestors(parents, i)) for i in range(len(parents))], np.int64)
    found = _chains_descend(_limbs(scene, ok, depth), parents)
    found.update(_trunk(scene, ok, depth, found))
    used: dict[int, str] = {}
    for role in ROLES:  # one joint, one role: the first listed keeps it
        if role in found and found[role] not in used:
            used[found[role]] = role
    return {role: used_i for used_i, role in sorted(used.items(), key=lambda kv: ROLES.index(kv[1]))}


def auto_joint_map(source: Scene, target: Scene) -> dict[str, str]:
    """{target joint name: source joint name}: the humanoid roles found in both, then equal names.

    A joint already paired by role is not paired again by name.
    """
    roles_s, roles_t = humanoid_roles(source), humanoid_roles(target)
    pairs = {target.nodes[roles_t[r]].name: source.nodes[roles_s[r]].name for r in ROLES if r in roles_s and r in roles_t}
    used_s = set(pairs.values())
    ok_s, ok_t = joint_candidates(source), joint_candidates(target)
    names_s = {n.name for i, n in enumerate(source.nodes) if ok_s[i]}
    for i, node in enumerate(target.nodes):
        name = node.name
        if ok_t[i] and name and name not in pairs and name in names_s and name not in used_s:
            pairs[name] = name
            used_s.add(name)
    return pairs
