"""Offscreen rendering (EGL; Mesa llvmpipe on machines without a GPU): assertions on pixels.

Skips only when no OpenGL 3.3 context can be created (reason: the one-line error
naming the system packages) or moderngl is not installed.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import animkit
from animkit.render import samples
from animkit.render.camera import Camera, animation_bounds, framed_camera
from animkit.render.context import OpenGLUnavailableError
from animkit.render.renderer import BACKGROUND, Renderer, skeleton_lines, with_morph_interpolation
from animkit.render.textures import load_textures, read_image
from helpers import corpus_dir

SIZE = (256, 256)
BG = np.round(np.asarray(BACKGROUND) * 255).astype(int)


@pytest.fixture(scope="module")
def demo() -> animkit.Scene:
    return animkit.demo_character()


def figure_mask(image: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels that are not the plain background (render with ground=False)."""
    return np.abs(image.astype(int) - BG).max(axis=-1) > 12


def differing(a: np.ndarray, b: np.ndarray, tol: int = 24) -> float:
    """Share of pixels whose largest channel difference exceeds ``tol`` (of 255)."""
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > tol))


@contextlib.contextmanager
def offscreen_context_for_test() -> Iterator[Any]:
    """One offscreen context for several renderers (each frees only its target), released afterwards."""
    from animkit.render.context import offscreen_context

    ctx = offscreen_context()
    try:
        yield ctx
    finally:
        ctx.release()


_BOUNDS: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def shot(renderer: Renderer, scene: animkit.Scene, anim: object, t: float, view: str = "front", **kw: object) -> np.ndarray:
    key = (id(scene), id(anim) if not isinstance(anim, str) else hash(anim))
    if key not in _BOUNDS:
        _BOUNDS[key] = animation_bounds(scene, anim, samples=16)
    bounds = _BOUNDS[key]
    cam = framed_camera(*bounds, view, SIZE[0] / SIZE[1])
    kw.setdefault("ground", False)
    return renderer.render(renderer.frame(anim, t), cam, bounds=bounds, **kw)


# -- camera (no OpenGL needed) -------------------------------------------------------------------


def project(cam: Camera, points: np.ndarray, aspect: float) -> np.ndarray:
    clip = (cam.projection(aspect) @ cam.view() @ np.c_[points, np.ones(len(points))].T).T
    return clip[:, :3] / clip[:, 3:]


@pytest.mark.parametrize("view", ["front", "side", "orbit"])
@pytest.mark.parametrize("aspect", [1.0, 16 / 9, 0.5])
def test_framed_camera_fits_the_box_tightly(view: str, aspect: float) -> None:
    lo, hi = np.array([-0.3, 0.0, -0.2]), np.array([0.3, 1.8, 0.6])
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T
    for az in ([None] if view != "orbit" else [0, 45, 90, 200, 315]):
        cam = framed_camera(lo, hi, view, aspect, azimuth=az)
        ndc = project(cam, corners, aspect)
        assert np.all(np.abs(ndc[:, :2]) <= 1.0), ndc
        assert np.all((ndc[:, 2] > -1) & (ndc[:, 2] < 1)), "corners clipped by near/far"
        if view != "orbit":
            assert np.abs(ndc[:, :2]).max() > 0.85  # tight: the margin is 8 %


def test_front_camera_looks_down_minus_z_and_side_down_minus_x() -> None:
    lo, hi = -np.ones(3), np.ones(3)
    front, side = framed_camera(lo, hi, "front", elevation=0.0), framed_camera(lo, hi, "side", elevation=0.0)
    np.testing.assert_allclose(front.eye / np.linalg.norm(front.eye), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(side.eye / np.linalg.norm(side.eye), [1, 0, 0], atol=1e-12)
    with pytest.raises(ValueError, match="view must be one of"):
        framed_camera(lo, hi, "top")


def test_animation_bounds_cover_every_sampled_vertex(demo: animkit.Scene) -> None:
    lo, hi = animation_bounds(demo, "walk")
    for t in np.linspace(0, 1, 7):
        p = animkit.evaluate(demo, "walk", t).meshes[0].positions
        assert np.all(p >= lo - 1e-6) and np.all(p <= hi + 1e-6)
    assert 1.6 < hi[1] - lo[1] < 2.0  # the 1.8 m figure


def test_skeleton_lines_join_joints_to_parents(demo: animkit.Scene) -> None:
    world = animkit.evaluate(demo, "walk", 0.0).node_world
    joints = demo.skins[0].joints
    lines, bone_vertices = skeleton_lines(demo, world, np.sort(joints))
    parents = demo.parents
    expected = sum(1 for j in joints if parents[j] >= 0 and parents[j] in set(joints.tolist()))
    assert bone_vertices == 2 * expected and lines.shape == (2 * expected, 6)
    np.testing.assert_allclose(lines[0::2, :3][0], world[parents[np.sort(joints)[1]], :3, 3])


def test_missing_opengl_is_one_line_naming_the_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    moderngl = pytest.importorskip("moderngl")

    def fail(*args: object, **kwargs: object) -> None:
        raise Exception("eglGetDisplay failed\n(no EGL)")

    monkeypatch.setattr(moderngl, "create_context", fail)
    monkeypatch.delenv("ANIMKIT_GL_BACKEND", raising=False)
    from animkit.render.context import offscreen_context

    with pytest.raises(OpenGLUnavailableError) as info:
        offscreen_context()
    message = str(info.value)
    assert "\n" not in message
    assert "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libgl1" in message and "egl: eglGetDisplay failed" in message


# -- pictures --------------------------------------------------------------------------------------


def test_demo_figure_covers_a_plausible_share_and_stays_inside(gl: None, demo: animkit.Scene) -> None:
    r = Renderer(demo, SIZE)
    try:
        for view in ("front", "side", "orbit"):
            for t in (0.0, 0.25, 0.5, 0.75):
                mask = figure_mask(shot(r, demo, "walk", t, view))
                share = mask.mean()
                assert 0.04 < share < 0.5, (view, t, share)
                rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
                assert rows[0] > 0 and rows[-1] < SIZE[1] - 1 and cols[0] > 0 and cols[-1] < SIZE[0] - 1
                assert rows[-1] - rows[0] > 0.7 * SIZE[1]  # framed on the clip: the figure is most of the height
    finally:
        r.release()


def test_silhouette_moves_between_two_times_of_the_walk(gl: None, demo: animkit.Scene) -> None:
    r = Renderer(demo, SIZE)
    try:
        a, b = (figure_mask(shot(r, demo, "walk", t, "side")) for t in (0.0, 0.5))
        again = figure_mask(shot(r, demo, "walk", 0.0, "side"))
    finally:
        r.release()
    moved = np.mean(a ^ b)
    assert moved > 0.02 and moved > 0.2 * a.mean(), moved  # legs and arms swap over half a cycle
    assert np.array_equal(a, again)  # deterministic


@pytest.mark.parametrize("t", [0.0, 0.3, 0.55, 0.8])
def test_gpu_and_cpu_skinning_give_the_same_picture(gl: None, demo: animkit.Scene, t: float) -> None:
    gpu, cpu = Renderer(demo, SIZE, skinning="gpu"), Renderer(demo, SIZE, skinning="cpu", ctx=None)
    try:
        a, b = shot(gpu, demo, "walk", t, "orbit", ground=True), shot(cpu, demo, "walk", t, "orbit", ground=True)
    finally:
        gpu.release()
        cpu.release()
    assert differing(a, b) < 0.01
    assert figure_mask(a).mean() > 0.04


def test_gpu_frame_lerp_matches_cpu_morph_and_nearest_differs(gl: None, demo: animkit.Scene) -> None:
    from animkit.ops.bake import bake

    baked = bake(demo, demo.animation("walk"), 10.0)  # coarse frames: lerp and nearest differ visibly
    clip = baked.animations[0]
    t = 0.15  # half-way between the frames at 0.1 s and 0.2 s
    gpu, cpu = Renderer(baked, SIZE, skinning="gpu"), Renderer(baked, SIZE, skinning="cpu")
    try:
        lerp_gpu, lerp_cpu = shot(gpu, baked, clip, t), shot(cpu, baked, clip, t)
        bounds = animation_bounds(baked, clip)
        cam = framed_camera(*bounds, "front", 1.0)
        nearest = gpu.render(gpu.frame(clip, t, "nearest"), cam, bounds=bounds, ground=False)
        frame_01 = gpu.render(gpu.frame(clip, 0.1, "lerp"), cam, bounds=bounds, ground=False)
        skeletal = Renderer(demo, SIZE)
        try:
            at_frame = skeletal.render(skeletal.frame("walk", 0.1), cam, bounds=bounds, ground=False)
        finally:
            skeletal.release()
    finally:
        gpu.release()
        cpu.release()
    assert differing(lerp_gpu, lerp_cpu) < 0.01
    assert differing(nearest, frame_01) < 0.002  # nearest (STEP) holds the frame at 0.1 s
    assert differing(nearest, lerp_gpu) > 0.002
    assert differing(at_frame, frame_01) < 0.01  # baked frames are the skeletal poses


def test_with_morph_interpolation_shares_arrays() -> None:
    scene = samples.baked(samples.walker(), fps=5.0)
    clip = scene.animations[0]
    step = with_morph_interpolation(clip, "STEP")
    assert step.samplers[0].interpolation == "STEP" and clip.samplers[0].interpolation == "LINEAR"
    assert np.shares_memory(step.samplers[0].frames, clip.samplers[0].frames)  # one-hot: the frames are the keys
    assert np.shares_memory(step.samplers[0].times, clip.samplers[0].times)


def test_skeleton_overlay_draws_yellow_bones(gl: None, demo: animkit.Scene) -> None:
    r = Renderer(demo, SIZE)
    try:
        plain, bones = shot(r, demo, "walk", 0.2), shot(r, demo, "walk", 0.2, skeleton=True)
    finally:
        r.release()

    def yellow(im: np.ndarray) -> int:
        return int(np.sum((im[..., 0] > 200) & (im[..., 1] > 160) & (im[..., 2] < 90)))

    assert yellow(plain) == 0 and yellow(bones) > 150


def test_gpu_skinning_more_than_four_influences_and_fallback(gl: None) -> None:
    scene = samples.walker()
    mesh = scene.meshes[0]
    pad = np.zeros_like(mesh.joints[:, :2])
    mesh.joints = np.concatenate([mesh.joints, pad + 1], axis=1)  # 6 influences, two of weight 0
    mesh.weights = np.concatenate([mesh.weights, pad.astype(np.float32)], axis=1)
    gpu, cpu = Renderer(scene, SIZE, skinning="gpu"), Renderer(scene, SIZE, skinning="cpu")
    try:
        assert gpu.draws[0].gpu_skinnable and gpu.draws[0].influences == 6
        assert differing(shot(gpu, scene, "walk", 0.3), shot(cpu, scene, "walk", 0.3)) < 0.01
    finally:
        gpu.release()
        cpu.release()


# -- textures ------------------------------------------------------------------------------------


def two_colour_texture() -> np.ndarray:
    img = np.zeros((32, 64, 4), np.uint8)
    img[..., 3] = 255
    img[:, :32, 0] = 230  # left half red
    img[:, 32:, 1] = 200  # right half green
    return img


@pytest.mark.parametrize("suffix", [".tga", ".bmp", ".pcx", ".jpg", ".png"])
def test_textured_quad_shows_its_texture_colours(gl: None, tmp_path: object, suffix: str) -> None:
    from PIL import Image

    path = tmp_path / f"tex{suffix}"  # type: ignore[operator]
    Image.fromarray(two_colour_texture()[..., :3]).save(path)
    np.testing.assert_allclose(read_image(path)[16, [8, 56], :3].astype(int), [[230, 0, 0], [0, 200, 0]], atol=12)
    scene = samples.textured_quad(str(path))
    textures = load_textures(scene)
    assert list(textures) == [0] and textures[0].shape == (32, 64, 4)
    r = Renderer(scene, SIZE, textures=textures)
    try:
        img = shot(r, scene, None, 0.0)
    finally:
        r.release()
    mid = SIZE[1] // 2
    left, right = img[mid, SIZE[0] // 2 - 40].astype(int), img[mid, SIZE[0] // 2 + 40].astype(int)
    assert left[0] > 120 and left[1] < 40 and left[2] < 40, left   # red, lit
    assert right[1] > 100 and right[0] < 40 and right[2] < 40, right


@pytest.mark.extra("render")
def test_unreadable_texture_warns_and_draws_base_colour(tmp_path: object) -> None:
    bad = tmp_path / "broken.tga"  # type: ignore[operator]
    bad.write_bytes(b"not an image")
    with pytest.warns(UserWarning, match="texture not readable"):
        assert load_textures(samples.textured_quad(str(bad))) == {}


def test_renderer_rejects_textures_of_the_wrong_shape(gl: None) -> None:
    with pytest.raises(ValueError, match=r"\(H, W, 4\) uint8"):
        Renderer(samples.textured_quad(), SIZE, textures={0: np.zeros((4, 4, 3), np.uint8)})


# -- corpus models -------------------------------------------------------------------------------


def test_md2_with_bmp_skin_shows_the_skin_colours(gl: None) -> None:
    path = corpus_dir() / "assimp" / "MD2" / "faerie.md2"
    scene = animkit.load(path)
    textures = load_textures(scene, path)
    assert 0 in textures
    r, plain = Renderer(scene, SIZE, textures=textures), Renderer(scene, SIZE)
    try:
        img, grey = shot(r, scene, "run", 0.2), shot(plain, scene, "run", 0.2)
    finally:
        r.release()
        plain.release()
    mask = figure_mask(img)
    assert 0.03 < mask.mean() < 0.5
    saturation = lambda im: (im.max(-1).astype(int) - im.min(-1))[mask].mean()  # noqa: E731
    assert saturation(grey) < 8 < saturation(img)  # untextured is grey, the skin is colourful
    skin = textures[0][..., :3].reshape(-1, 3).mean(0)
    drawn = img[mask].mean(0)
    assert np.argmax(drawn) == np.argmax(skin) or np.corrcoef(drawn, skin)[0, 1] > 0.5


def test_quake3_player_with_weapon_renders_tags_and_textures(gl: None) -> None:
    root = corpus_dir() / "openarena" / "models"
    player = animkit.load(root / "players" / "major", weapon=str(root / "weapons2" / "shotgun" / "shotgun.md3"))
    from animkit.io.quake.player import player_animation

    anim = player_animation(player, "LEGS_RUN", "TORSO_STAND")
    textures = load_textures(player, root / "players" / "major")
    assert len(textures) >= 4  # lower, torso, head, shotgun
    r = Renderer(player, SIZE, textures=textures)
    try:
        img = shot(r, player, anim, 0.2, "side", skeleton=True)
        moved = shot(r, player, anim, 0.4, "side")
        still = shot(r, player, anim, 0.2, "side")
    finally:
        r.release()
    assert 0.03 < figure_mask(still).mean() < 0.5
    assert np.mean(figure_mask(still) ^ figure_mask(moved)) > 0.005  # LEGS_RUN moves the legs
    blue_axis = np.sum((img[..., 2] > 200) & (img[..., 0] < 60) & (img[..., 1] < 60))
    assert blue_axis > 10  # tag axes drawn


def test_bvh_without_meshes_draws_its_skeleton(gl: None) -> None:
    scene = animkit.load(corpus_dir() / "assimp" / "BVH" / "Boxing_Toes.bvh")
    r = Renderer(scene, SIZE)
    try:
        img = shot(r, scene, None, 1.0)
    finally:
        r.release()
    yellow = (img[..., 0] > 200) & (img[..., 1] > 160) & (img[..., 2] < 90)
    assert yellow.sum() > 100


def morphing_walker(weights: np.ndarray) -> animkit.Scene:
    """The skinned walker with 3 blend shapes (belly, arms, head), weights keyed over the walk."""
    scene = samples.walker()
    mesh = scene.meshes[0]
    p = mesh.positions
    shapes = np.zeros((3, *p.shape), np.float32)
    shapes[0, :, 2] = 0.12 * ((p[:, 1] > 0.9) & (p[:, 1] < 1.3))  # belly forward
    shapes[1, :, 0] = 0.10 * np.sign(p[:, 0]) * (np.abs(p[:, 0]) > 0.18)  # arms out
    shapes[2, :, 1] = 0.10 * (p[:, 1] > 1.55)  # taller head
    mesh.morph_targets = shapes
    times = np.array([0.0, 1.0])
    scene.animations[0].samplers.append(animkit.Sampler(times, np.stack([np.zeros(3), weights]), "LINEAR"))
    scene.animations[0].channels.append(animkit.Channel(len(scene.animations[0].samplers) - 1, len(scene.nodes) - 1, "weights"))
    return scene


@pytest.mark.parametrize("weights", [[1.0, 0.0, 0.0], [0.8, 0.6, 0.0], [0.8, 0.6, 1.0]], ids=["one", "two", "three-cpu-morph"])
def test_morph_then_skin_gpu_matches_cpu(gl: None, weights: list[float]) -> None:
    scene = morphing_walker(np.asarray(weights))
    plain = samples.walker()
    gpu, cpu, ref = Renderer(scene, SIZE), Renderer(scene, SIZE, skinning="cpu"), Renderer(plain, SIZE)
    try:
        bounds = animation_bounds(scene, "walk")
        cam = framed_camera(*bounds, "orbit", 1.0)  # three-quarter view: every blend shape changes the outline
        a, b = (r.render(r.frame("walk", 0.7), cam, ground=False) for r in (gpu, cpu))
        c = ref.render(ref.frame("walk", 0.7), cam, ground=False)
    finally:
        for r in (gpu, cpu, ref):
            r.release()
    assert differing(a, b) < 0.01
    assert differing(a, c) > 0.01  # the blend shapes show


def test_streamed_morph_targets_give_the_same_picture(gl: None, monkeypatch: pytest.MonkeyPatch) -> None:
    import animkit.render.renderer as renderer_module

    scene = samples.baked(samples.walker(), fps=8.0)
    clip = scene.animations[0]
    resident = Renderer(scene, SIZE)
    monkeypatch.setattr(renderer_module, "RESIDENT_TARGET_BYTES", 0)
    streamed = Renderer(scene, SIZE)
    try:
        assert resident.draws[0].targets is not None and streamed.draws[0].targets is None
        a, b = shot(resident, scene, clip, 0.33), shot(streamed, scene, clip, 0.33)
    finally:
        resident.release()
        streamed.release()
    assert differing(a, b) == 0.0


@pytest.mark.parametrize("name", ["X/BCN_Epileptic.X", "X/Testwuson.X", "X/anim_test.x", "MD2/sydney.md2"])
@pytest.mark.filterwarnings("ignore::animkit.LossyConversionWarning")
def test_corpus_models_gpu_and_cpu_agree(gl: None, name: str) -> None:
    scene = animkit.load(corpus_dir() / "assimp" / name)
    clip = scene.animation(None)
    assert clip is not None and (scene.skins or scene.meshes[0].num_morph_targets)
    t = 0.37 * clip.duration
    gpu, cpu = Renderer(scene, SIZE), Renderer(scene, SIZE, skinning="cpu")
    try:
        a, b = shot(gpu, scene, clip, t, "orbit"), shot(cpu, scene, clip, t, "orbit")
    finally:
        gpu.release()
        cpu.release()
    assert differing(a, b) < 0.01
    assert 0.02 < figure_mask(a).mean() < 0.7


# -- meshes with nothing to draw (issue 18) ------------------------------------------------------


def with_empty_meshes(scene: animkit.Scene) -> animkit.Scene:
    """``scene`` plus two meshes with nothing to draw: "hollow" (mesh 0's vertices, skin and morph
    targets, moved 50 m away, no triangles) and "void" (no vertices); hollow plays mesh 0's weights."""
    base = scene.meshes[0]
    figure = next(i for i, n in enumerate(scene.nodes) if n.mesh == 0)
    hollow = animkit.Mesh("hollow", base.positions + 50.0, np.zeros((0, 3)), normals=base.normals, uvs=base.uvs,
                          joints=base.joints, weights=base.weights, morph_targets=base.morph_targets,
                          morph_normals=base.morph_normals, material=base.material)
    nodes = [*scene.nodes, animkit.Node("hollow", -1, mesh=len(scene.meshes), skin=scene.nodes[figure].skin),
             animkit.Node("void", -1, mesh=len(scene.meshes) + 1)]
    clips = [animkit.Animation(a.name, a.samplers, a.channels + [animkit.Channel(c.sampler, len(scene.nodes), c.path)
                                                                 for c in a.channels if c.node == figure], a.extras)
             for a in scene.animations]
    return animkit.Scene(nodes, [*scene.meshes, hollow, animkit.Mesh("void")], scene.skins, clips, scene.materials)


@pytest.mark.parametrize(("source", "modes"), [("skinned", ["source"]), ("frames", ["source", "nearest", "lerp"])])
@pytest.mark.parametrize("skinning", ["gpu", "cpu"])
def test_meshes_without_triangles_are_skipped_on_every_path(gl: None, source: str, skinning: str,
                                                            modes: list[str]) -> None:
    plain = samples.walker() if source == "skinned" else samples.baked(samples.walker(), fps=10.0)
    scene = with_empty_meshes(plain)
    clip = 0
    bounds = animation_bounds(scene, clip, samples=8)
    for lo, hi in zip(bounds, animation_bounds(plain, clip, samples=8), strict=True):
        np.testing.assert_array_equal(lo, hi)  # the far-away hollow vertices do not widen the framing
    cam = framed_camera(*bounds, "orbit", 1.0)
    with offscreen_context_for_test() as ctx:
        a, b = (Renderer(s, (96, 96), skinning=skinning, ctx=ctx) for s in (scene, plain))
        assert [d.node for d in a.draws] == [d.node for d in b.draws]  # only the figure
        for mode in modes:
            with_empty = a.render(a.frame(clip, 0.35, mode), cam, bounds=bounds, ground=False)
            reference = b.render(b.frame(clip, 0.35, mode), cam, bounds=bounds, ground=False)
            assert np.array_equal(with_empty, reference), mode
            assert 0.05 < figure_mask(reference).mean()


def test_bounds_of_points_in_one_place_are_a_two_unit_box() -> None:
    from animkit.render.camera import bounds_of_points

    lo, hi = bounds_of_points(np.tile([[1.0, 2.0, 3.0]], (4, 1)))  # the nodes of a model with nothing to draw
    np.testing.assert_array_equal(lo, [0, 1, 2])
    np.testing.assert_array_equal(hi, [2, 3, 4])
    lo, hi = bounds_of_points(np.array([[0.0, 0, 0], [2, 1, 0]]))
    np.testing.assert_allclose(lo, [-0.002, -0.002, -0.002])  # a real box: widened by 1e-3 of its size only
    np.testing.assert_allclose(hi, [2.002, 1.002, 0.002])


def test_nothing_to_draw_shows_the_floor_and_warns_once(gl: None) -> None:
    import warnings

    quad = samples.textured_quad().meshes[0]
    quad.indices = quad.indices[:0]
    hollow = animkit.Scene([animkit.Node("quad", mesh=0), animkit.Node("void", mesh=1)], [quad, animkit.Mesh("void")])
    bounds = animation_bounds(samples.textured_quad())
    cam = framed_camera(*bounds, "orbit", 1.0)
    with offscreen_context_for_test() as ctx, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = Renderer(hollow, (96, 96), ctx=ctx)
        pictures = [r.render(r.frame(None, t), cam, bounds=bounds) for t in (0.0, 0.5)]
        assert [str(w.message) for w in caught] == [
            "nothing to draw: none of its 2 meshes has triangles; the picture shows the floor"]
        floor = Renderer(animkit.Scene(), (96, 96), ctx=ctx)
        assert "the scene has no meshes" in str(caught[-1].message)
        empty_floor = floor.render(floor.frame(None, 0.0), cam, bounds=bounds)
        bones = Renderer(animkit.Scene(samples.walker().nodes[:-1]), (96, 96), ctx=ctx)
        assert len(caught) == 2  # a skeleton without meshes (BVH) is a picture, not a warning
    assert r.draws == [] and bones.draws == []
    assert np.array_equal(pictures[0], empty_floor) and np.array_equal(pictures[1], empty_floor)
    assert np.abs(empty_floor.astype(int) - BG).max(-1).mean() > 1  # the checker floor is there


def test_skeleton_lines_keep_their_width_on_a_shared_context(gl: None) -> None:
    """A released renderer left a stale GL error that the next one took for 'wide lines unsupported'."""
    skeleton = animkit.Scene(samples.walker().nodes[:-1], animations=samples.walker().animations)
    bounds = animation_bounds(skeleton, "walk", samples=4)
    cam = framed_camera(*bounds, "front", 1.0)
    pictures = []
    with offscreen_context_for_test() as ctx:
        for _ in range(2):
            r = Renderer(skeleton, (96, 96), ctx=ctx, samples=0)
            pictures.append(r.render(r.frame("walk", 0.2), cam, bounds=bounds, ground=False))
            r.release()
    yellow = [int(np.sum((p[..., 0] > 200) & (p[..., 1] > 160) & (p[..., 2] < 90))) for p in pictures]
    assert yellow[0] > 150 and np.array_equal(pictures[0], pictures[1]), yellow
