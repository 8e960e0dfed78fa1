"""The moderngl renderer: draws Frames (never reads files).

``Renderer(scene, size, skinning="gpu")`` uploads every mesh once.  Per frame:

- GPU path: the CPU computes only the joint palettes (J matrices) and the morph
  weights; the vertex shader skins (up to 8 influences, palette in a float
  texture) and lerps the two morph targets in play, bound as vertex attributes
  at their offset in the resident target buffer (or streamed when the targets
  exceed ``RESIDENT_TARGET_BYTES``).  Meshes the shader cannot do (more than 8
  influences, more than 2 non-zero morph weights) fall back to the CPU per mesh.
- CPU path: ``animkit.anim`` deforms the meshes and the result is uploaded.

Both paths give the same picture.  Meshes without triangles or without vertices
are skipped (see ``camera.drawable``); a scene with nothing to draw gives the floor
and one warning (a scene without meshes, such as BVH, is drawn as its skeleton).
Textures come in as arrays (``material index -> (H, W, 4) uint8``, see
``animkit.render.textures``).
Output images are (H, W, 3) uint8, row 0 at the top; with ``transparent`` (H, W, 4) RGBA,
alpha 0 where nothing is drawn (straight, not premultiplied, colour).  ``draw(shadow=True)``
adds a soft contact shadow on the floor plane (``animkit.render.shadow``).
"""

from __future__ import annotations

import warnings
from typing import Any, cast

import numpy as np

from animkit.anim.evaluate import deform_meshes
from animkit.anim.frame import Frame, MeshFrame
from animkit.anim.morph import active_targets, morph
from animkit.anim.pose import PosePlan
from animkit.anim.skinning import normal_palette, palette_dual_quaternions, rigid, skin_palette
from animkit.render import shaders
from animkit.render.camera import Camera, drawable
from animkit.render.context import offscreen_context
from animkit.render.shadow import AMBIENT_HEIGHT, CONTACT_HEIGHT, ContactShadow
from animkit.render.shadow import STRENGTH as SHADOW_STRENGTH
from animkit.render.target import OffscreenTarget
from animkit.scene.model import Animation, Interpolation, Scene

SKINNING_MODES = ("gpu", "cpu")
SKINNING_METHODS = ("lbs", "dqs")
MAX_GPU_INFLUENCES = 8
RESIDENT_TARGET_BYTES = 256 << 20
BACKGROUND = (0.16, 0.18, 0.21)
LIGHT_DIR = np.array([0.45, 0.8, 0.6])


def gl_matrix(m: np.ndarray) -> bytes:
    """float32 bytes of a (n, n) matrix in OpenGL's column-major order."""
    return np.asarray(m, dtype=np.float32).T.tobytes()


def with_morph_interpolation(animation: Animation, interpolation: str) -> Animation:
    """The clip with every ``weights`` sampler switched to STEP (nearest frame) or LINEAR (lerp).

    Shares the key arrays (no copy); used for the viewer's frame-vs-keyframe toggle.
    """
    weight_samplers = {ch.sampler for ch in animation.channels if ch.path == "weights"}
    samplers = [s.with_interpolation(cast(Interpolation, interpolation)) if i in weight_samplers else s
                for i, s in enumerate(animation.samplers)]
    return Animation(animation.name, samplers, animation.channels, animation.extras)


class _MeshDraw:
    """GPU buffers of one mesh instance (a node with a mesh)."""

    def __init__(self, ctx: Any, prog: Any, scene: Scene, node: int) -> None:
        self.node = node
        mesh_index = scene.nodes[node].mesh
        assert mesh_index is not None  # a draw is made for a node with a mesh
        self.mesh_index = mesh_index
        mesh = scene.meshes[mesh_index]
        self.mesh = mesh
        v = mesh.num_vertices
        self.skin = scene.nodes[node].skin if mesh.skinned else None
        self.influences = 0 if self.skin is None or mesh.joints is None else int(mesh.joints.shape[1])
        self.gpu_skinnable = self.influences <= MAX_GPU_INFLUENCES
        self.vao = ctx.vertex_array(prog, [], index_buffer=ctx.buffer(mesh.indices.astype(np.uint32)),
                                    index_element_size=4)
        self.base_pos = ctx.buffer(mesh.positions)
        self.base_nrm = ctx.buffer(mesh.normals) if mesh.normals is not None else None
        self.dyn_pos = ctx.buffer(reserve=max(v, 1) * 12, dynamic=True)
        self.dyn_nrm = ctx.buffer(reserve=max(v, 1) * 12, dynamic=True) if mesh.normals is not None else None
        if mesh.uvs is not None:
            self.vao.bind(2, "f", ctx.buffer(mesh.uvs), "2f")
        if mesh.colors is not None:
            self.vao.bind(3, "f", ctx.buffer(mesh.colors), "4f")
        if self.skin is not None and self.gpu_skinnable:
            assert mesh.joints is not None and mesh.weights is not None  # mesh.skinned
            k8 = np.zeros((v, 8), np.uint32)
            w8 = np.zeros((v, 8), np.float32)
            k8[:, : self.influences] = mesh.joints
            w8[:, : self.influences] = mesh.weights
            jbuf, wbuf = ctx.buffer(k8), ctx.buffer(w8)
            self.vao.bind(4, "i", jbuf, "4u", offset=0, stride=32)
            self.vao.bind(5, "f", wbuf, "4f", offset=0, stride=32)
            self.vao.bind(6, "i", jbuf, "4u", offset=16, stride=32)
            self.vao.bind(7, "f", wbuf, "4f", offset=16, stride=32)
        self.targets = self.ntargets = None
        self.stream: list[Any] = []
        if mesh.morph_targets is not None:
            resident = mesh.morph_targets.nbytes * (2 if mesh.morph_normals is not None else 1) <= RESIDENT_TARGET_BYTES
            if resident:
                self.targets = ctx.buffer(mesh.morph_targets)
                if mesh.morph_normals is not None:
                    self.ntargets = ctx.buffer(mesh.morph_normals)
            else:
                self.stream = [ctx.buffer(reserve=v * 12, dynamic=True) for _ in range(4)]
        self._bound: tuple[Any, ...] | None = None

    def bind_vertices(self, dynamic: bool) -> None:
        """Point in_pos / in_nrm at the base (GPU deform) or the CPU-deformed buffers."""
        key = ("dyn",) if dynamic else ("base",)
        if self._bound == key:
            return
        self._bound = key
        self.vao.bind(0, "f", self.dyn_pos if dynamic else self.base_pos, "3f")
        nrm = self.dyn_nrm if dynamic else self.base_nrm
        if nrm is not None:
            self.vao.bind(1, "f", nrm, "3f")

    def bind_targets(self, pair: tuple[int, int]) -> None:
        """Bind morph targets ``pair`` as the attributes in_dpa/in_dpb (and normals)."""
        stride = self.mesh.num_vertices * 12
        sources = [(self.targets, self.mesh.morph_targets, 8), (self.ntargets, self.mesh.morph_normals, 10)]
        for slot, (buf, frames, loc) in enumerate(sources):
            if frames is None:
                continue
            for k, index in enumerate(pair):
                if buf is not None:
                    self.vao.bind(loc + k, "f", buf, "3f", offset=index * stride)
                else:
                    s = self.stream[2 * slot + k]
                    s.write(frames[index])
                    self.vao.bind(loc + k, "f", s, "3f")


class Renderer:
    """Draws Frames of one Scene, offscreen (``render``) or into the bound framebuffer (``draw``).

    size : (width, height) pixels of the offscreen image; skinning : "gpu" or
    "cpu" (where it runs); method : "lbs" (linear blend) or "dqs" (dual quaternions);
    textures : material index -> (H, W, 4) uint8 RGBA, row 0 = image top;
    background : (3,) RGB in 0..1; transparent : clear to alpha 0 (``render`` then gives RGBA);
    ctx : an existing moderngl context, else a new standalone (EGL) one;
    window : draw into the caller's framebuffer (``draw``) instead of an offscreen target.
    """

    def __init__(self, scene: Scene, size: tuple[int, int] = (512, 512), *, skinning: str = "gpu",
                 textures: dict[int, np.ndarray] | None = None, ctx: Any = None, window: bool = False,
                 samples: int = 4, background: tuple[float, float, float] = BACKGROUND, method: str = "lbs",
                 transparent: bool = False) -> None:
        if skinning not in SKINNING_MODES:
            raise ValueError(f"Renderer: skinning must be one of {SKINNING_MODES}, got {skinning!r}")
        if method not in SKINNING_METHODS:
            raise ValueError(f"Renderer: method must be one of {SKINNING_METHODS}, got {method!r}")
        self.scene, self.skinning, self.background, self.method = scene, skinning, tuple(background), method
        self.transparent = transparent
        self.owns_ctx = ctx is None
        self.ctx = ctx if ctx is not None else offscreen_context()
        self.size = (int(size[0]), int(size[1]))
        self.samples = samples
        with self.ctx:  # several contexts may exist: create the objects in this one
            self._build(textures or {}, window)

    def _build(self, textures: dict[int, np.ndarray], window: bool) -> None:
        c, scene = self.ctx, self.scene
        self.target = None if window else OffscreenTarget(c, self.size, self.samples)
        self.prog = c.program(vertex_shader=shaders.MESH_VS, fragment_shader=shaders.MESH_FS)
        self.ground_prog = c.program(vertex_shader=shaders.GROUND_VS, fragment_shader=shaders.GROUND_FS)
        self.lines_prog = c.program(vertex_shader=shaders.LINES_VS, fragment_shader=shaders.LINES_FS)
        self.draws = [_MeshDraw(c, self.prog, scene, i) for i, n in enumerate(scene.nodes)
                      if n.mesh is not None and drawable(scene.meshes[n.mesh])]
        self.palettes = {s: c.texture((6, max(sk.num_joints, 1)), 4, dtype="f4") for s, sk in enumerate(scene.skins)}
        for tex in self.palettes.values():
            tex.filter = (c.NEAREST, c.NEAREST)
        self.textures = {m: self._upload_texture(img) for m, img in textures.items()}
        self.skeleton_nodes = skeleton_nodes(scene)
        self._plans: dict[tuple[int, str], PosePlan] = {}
        self._ground: tuple[Any, np.ndarray, np.ndarray] | None = None
        self._lines = c.buffer(reserve=64, dynamic=True)
        self._shadow: ContactShadow | None = None
        placed = len({n.mesh for n in scene.nodes if n.mesh is not None})
        self.skeleton_only = not placed  # a scene without meshes (BVH, a tag-only .md3) is drawn as its skeleton
        if not self.draws:
            self._warn_nothing_to_draw(placed)

    def _warn_nothing_to_draw(self, placed: int) -> None:
        """One warning when no mesh can be drawn, unless the skeleton of a scene without meshes is the picture."""
        rest = np.broadcast_to(np.eye(4), (len(self.scene.nodes), 4, 4))
        if self.skeleton_only and skeleton_lines(self.scene, rest, self.skeleton_nodes)[0].shape[0]:
            return
        what = {0: "the scene has no meshes", 1: "its one mesh has no triangles"}.get(
            placed, f"none of its {placed} meshes has triangles")
        warnings.warn(f"nothing to draw: {what}; the picture shows the floor", stacklevel=4)

    def resize(self, size: tuple[int, int]) -> None:
        """Give the offscreen target a new (width, height) (the viewer does so when its window changes)."""
        size = (int(size[0]), int(size[1]))
        if size != self.size or self.target is None:
            if self.target is not None:
                self.target.release()
            self.size = size
            self.target = OffscreenTarget(self.ctx, size, self.samples)

    # -- frames ------------------------------------------------------------------------------

    def plan(self, animation: Animation | None, morph_mode: str = "source") -> PosePlan:
        """A cached PosePlan; morph_mode "nearest" / "lerp" overrides the weights' interpolation."""
        key = (id(animation), morph_mode)
        if key not in self._plans:
            anim = animation
            if animation is not None and morph_mode in ("nearest", "lerp"):
                anim = with_morph_interpolation(animation, "STEP" if morph_mode == "nearest" else "LINEAR")
            self._plans[key] = PosePlan(self.scene, anim)
        return self._plans[key]

    def frame(self, animation: Animation | str | int | None, time: float, morph_mode: str = "source") -> Frame:
        """The Frame this renderer needs at ``time``: pose only (GPU) or deformed meshes too (CPU)."""
        anim = animation if animation is None or isinstance(animation, Animation) else self.scene.animation(animation)
        plan = self.plan(anim, morph_mode)
        world = plan.world_batch(float(time))[0]
        weights = plan.sample_weights(float(time))
        meshes = deform_meshes(self.scene, weights, world, self.method) if self.skinning == "cpu" else []
        return Frame(float(time), world, meshes, weights, plan)

    # -- drawing -----------------------------------------------------------------------------

    def render(self, frame: Frame, camera: Camera, **options: Any) -> np.ndarray:
        """(H, W, 3) uint8 image of ``frame`` seen by ``camera`` (offscreen renderers only)."""
        if self.target is None:
            raise ValueError("Renderer.render: this renderer draws into a window; use draw()")
        with self.ctx:
            self.target.use()
            self.draw(frame, camera, viewport=(0, 0, *self.size), **options)
            return self.target.read(alpha=self.transparent)

    def draw(self, frame: Frame, camera: Camera, viewport: tuple[int, int, int, int] | None = None, *,
             skeleton: bool = False, ground: bool = True, bounds: tuple[np.ndarray, np.ndarray] | None = None,
             clear: bool = True, shadow: bool = False) -> None:
        """Draw into the bound framebuffer.  bounds: (lo, hi) of the animation, for the ground and the shadow;
        shadow: a soft contact shadow on the floor plane (drawn with or without the floor)."""
        c = self.ctx
        vp = viewport or (0, 0, *self.size)
        c.disable(c.CULL_FACE | c.BLEND)
        cpu_meshes = self._cpu_meshes(frame)
        uploaded: set[int] = set()  # skin palettes written this frame (both passes use them)
        shadow = shadow and bounds is not None and bool(self.draws)
        if shadow and bounds is not None:
            self._update_shadow(frame, bounds, cpu_meshes, uploaded)
        c.viewport = vp
        if clear:
            c.scissor = vp
            c.clear(*self.background, 0.0 if self.transparent else 1.0, depth=1.0)
            c.scissor = None
        view_proj = camera.projection(vp[2] / max(vp[3], 1)) @ camera.view()
        c.enable(c.DEPTH_TEST)
        if (ground or shadow) and bounds is not None:
            self._draw_ground(view_proj, bounds, ground, shadow)
        self._draw_meshes(frame, view_proj, np.asarray(camera.eye, np.float64), cpu_meshes, uploaded)
        if skeleton or self.skeleton_only:
            self.draw_skeleton(frame.node_world, view_proj, bounds)

    def _update_shadow(self, frame: Frame, bounds: tuple[np.ndarray, np.ndarray], cpu_meshes: dict[int, MeshFrame],
                       uploaded: set[int]) -> None:
        """Draw the meshes from above into the contact-shadow mask (see ``animkit.render.shadow``)."""
        if self._shadow is None:
            self._shadow = ContactShadow(self.ctx)
        lo, hi = bounds
        height = max(float(hi[1] - lo[1]), 1e-6)
        self.prog["u_shadow_heights"].value = (float(lo[1]), CONTACT_HEIGHT * height, AMBIENT_HEIGHT * height)

        def draw(view_proj: np.ndarray) -> None:
            self._draw_meshes(frame, view_proj, np.array([0.0, 1e6, 0.0]), cpu_meshes, uploaded, shadow_pass=True)

        self._shadow.update(bounds, draw)

    def _draw_meshes(self, frame: Frame, view_proj: np.ndarray, eye: np.ndarray, cpu_meshes: dict[int, MeshFrame],
                     uploaded: set[int], shadow_pass: bool = False) -> None:
        p = self.prog
        p["u_view_proj"].write(gl_matrix(view_proj))
        p["u_light_dir"].value = tuple(LIGHT_DIR)
        p["u_eye"].value = tuple(eye)
        p["u_shadow"].value = int(shadow_pass)
        weights = frame.weights
        for d in self.draws:
            if d.node in cpu_meshes:
                mf = cpu_meshes[d.node]
                self._set_cpu(d, mf.positions, mf.normals)
            else:
                self._set_gpu(d, frame, weights.get(d.node), uploaded)
            self._set_material(d)
            d.vao.render(self.ctx.TRIANGLES)

    def _cpu_meshes(self, frame: Frame) -> dict[int, MeshFrame]:
        """CPU-deformed meshes by node: all (cpu mode) or those the shader cannot deform."""
        need = [d for d in self.draws if self.skinning == "cpu" or not d.gpu_skinnable]
        if not need:
            return {}
        have = {mf.node: mf for mf in frame.meshes}
        if all(d.node in have for d in need):
            return {d.node: have[d.node] for d in need}
        if frame.plan is None:  # a bare Frame: rigid meshes at their world matrices
            return {d.node: MeshFrame(d.node, d.mesh_index, *rigid(frame.node_world[d.node], d.mesh.positions,
                                                                     d.mesh.normals)) for d in need}
        done = {mf.node: mf for mf in deform_meshes(self.scene, frame.weights, frame.node_world, self.method)}
        return {d.node: done[d.node] for d in need}

    def _set_cpu(self, d: _MeshDraw, positions: np.ndarray, normals: np.ndarray | None) -> None:
        d.dyn_pos.write(np.ascontiguousarray(positions, np.float32))
        if normals is not None and d.dyn_nrm is not None:
            d.dyn_nrm.write(np.ascontiguousarray(normals, np.float32))
        d.bind_vertices(dynamic=True)
        p = self.prog
        p["u_model"].write(gl_matrix(np.eye(4)))
        p["u_normal_mat"].write(gl_matrix(np.eye(3)))
        p["u_skinned"].value, p["u_morph"].value = 0, 0
        p["u_has_normals"].value = int(normals is not None)

    def _set_gpu(self, d: _MeshDraw, frame: Frame, w: np.ndarray | None, uploaded: set[int]) -> None:
        p = self.prog
        mesh = d.mesh
        p["u_morph"].value = 0
        if w is not None and mesh.morph_targets is not None:
            idx, vals = active_targets(w)
            if idx.shape[0] <= 2:
                pair = (int(idx[0]) if idx.shape[0] else 0, int(idx[-1]) if idx.shape[0] else 0)
                wv = (float(vals[0]) if idx.shape[0] else 0.0, float(vals[1]) if idx.shape[0] == 2 else 0.0)
                d.bind_targets(pair)
                d.bind_vertices(dynamic=False)
                p["u_morph"].value = 2 if mesh.morph_normals is not None and mesh.normals is not None else 1
                p["u_morph_w"].value = wv
            else:  # many blend shapes at once: morph on the CPU, skin on the GPU
                d.dyn_pos.write(morph(mesh.positions, mesh.morph_targets, w))
                if d.dyn_nrm is not None:
                    assert mesh.normals is not None  # a normals buffer is made for a mesh with normals
                    nrm = mesh.normals if mesh.morph_normals is None else morph(mesh.normals, mesh.morph_normals, w, True)
                    d.dyn_nrm.write(nrm)
                d.bind_vertices(dynamic=True)
        else:
            d.bind_vertices(dynamic=False)
        p["u_has_normals"].value = int(mesh.normals is not None)
        if d.skin is not None:
            self._upload_palette(d.skin, frame.node_world, uploaded)
            self.palettes[d.skin].use(location=1)
            p["u_palette"].value = 1
            p["u_skinned"].value = 1
            p["u_method"].value = int(self.method == "dqs")
            p["u_influences"].value = 4 if d.influences <= 4 else 8
        else:
            world = frame.node_world[d.node]
            p["u_skinned"].value = 0
            p["u_model"].write(gl_matrix(world))
            p["u_normal_mat"].write(gl_matrix(np.linalg.inv(world[:3, :3]).T))

    def _upload_palette(self, skin_index: int, world: np.ndarray, uploaded: set[int]) -> None:
        if skin_index in uploaded:
            return
        skin = self.scene.skins[skin_index]
        pal = skin_palette(world, skin.joints, skin.inverse_bind)
        rows = np.zeros((skin.num_joints, 6, 4), np.float32)
        if self.method == "dqs":  # texels: real, dual quaternion, uniform scale (shaders.MESH_VS blend_dq)
            real, dual = palette_dual_quaternions(pal)
            rows[:, 0], rows[:, 1] = real, dual
            rows[:, 2, 0] = np.cbrt(np.linalg.det(pal[:, :3, :3]))
        else:
            rows[:, :3, :] = pal[:, :3, :]
            rows[:, 3:, :3] = normal_palette(pal)
        self.palettes[skin_index].write(rows.tobytes())
        uploaded.add(skin_index)

    def _set_material(self, d: _MeshDraw) -> None:
        p = self.prog
        mat = self.scene.materials[d.mesh.material] if d.mesh.material is not None and d.mesh.material < len(
            self.scene.materials) else None
        p["u_base_color"].value = tuple(float(x) for x in (mat.base_color if mat is not None else (0.8, 0.8, 0.8, 1.0)))
        tex = self.textures.get(d.mesh.material) if d.mesh.material is not None else None
        has_tex = tex is not None and d.mesh.uvs is not None
        p["u_has_texture"].value = int(has_tex)
        if has_tex and tex is not None:
            tex.use(location=0)
            p["u_texture"].value = 0
        p["u_has_colors"].value = int(d.mesh.colors is not None)

    def _upload_texture(self, image: np.ndarray) -> Any:
        img = np.ascontiguousarray(image, dtype=np.uint8)
        if img.ndim != 3 or img.shape[2] != 4:
            raise ValueError(f"Renderer: textures must be (H, W, 4) uint8, got {img.shape}")
        tex = self.ctx.texture((img.shape[1], img.shape[0]), 4, img.tobytes())
        tex.build_mipmaps()
        tex.filter = (self.ctx.LINEAR_MIPMAP_LINEAR, self.ctx.LINEAR)
        tex.repeat_x = tex.repeat_y = True
        return tex

    # -- ground and skeleton -----------------------------------------------------------------

    def _draw_ground(self, view_proj: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], floor: bool = True,
                     shadow: bool = False) -> None:
        lo, hi = (np.asarray(b, np.float64) for b in bounds)
        if self._ground is None or not (np.array_equal(self._ground[1], lo) and np.array_equal(self._ground[2], hi)):
            centre = (lo + hi) / 2.0
            r = 1.6 * max(float(np.linalg.norm((hi - lo)[[0, 2]])), float(hi[1] - lo[1]))
            y = lo[1]
            quad = np.array([[-r, y, -r], [r, y, -r], [r, y, r], [-r, y, -r], [r, y, r], [-r, y, r]], np.float32)
            quad[:, [0, 2]] += centre[[0, 2]].astype(np.float32)
            vao = self.ctx.vertex_array(self.ground_prog, [(self.ctx.buffer(quad), "3f", "in_pos")])
            self._ground = (vao, lo, hi)
            g = self.ground_prog
            g["u_centre"].value = tuple(centre)
            g["u_cell"].value = max(float(hi[1] - lo[1]), float(np.max(hi - lo))) / 4.0
            g["u_radius"].value = r
        g = self.ground_prog
        g["u_background"].value = tuple(self.background)
        g["u_view_proj"].write(gl_matrix(view_proj))
        g["u_floor"].value = int(floor)
        g["u_transparent"].value = int(self.transparent)
        g["u_shadow_strength"].value = SHADOW_STRENGTH if shadow and self._shadow is not None else 0.0
        if shadow and self._shadow is not None and self._shadow.box is not None:
            self._shadow.soft.use(location=2)
            g["u_shadow"].value = 2
            g["u_shadow_box"].value = self._shadow.box[:3]
        self.ctx.polygon_offset = (1.0, 1.0)
        self._ground[0].render(self.ctx.TRIANGLES)
        self.ctx.polygon_offset = (0.0, 0.0)

    def draw_skeleton(self, node_world: np.ndarray, view_proj: np.ndarray,
                      bounds: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Bones (node -> parent lines), joints (points) and tag axes, drawn over the meshes."""
        verts, num_bone_vertices = skeleton_lines(self.scene, node_world, self.skeleton_nodes, bounds)
        if verts.shape[0] == 0:
            return
        data = verts.astype(np.float32).tobytes()
        if len(data) > self._lines.size:
            self._lines.orphan(len(data) * 2)
        self._lines.write(data)
        vao = self.ctx.vertex_array(self.lines_prog, [(self._lines, "3f 3f", "in_pos", "in_col")])
        c = self.ctx
        c.disable(c.DEPTH_TEST)
        c.enable(c.PROGRAM_POINT_SIZE)
        self.lines_prog["u_view_proj"].write(gl_matrix(view_proj))
        self.lines_prog["u_point_size"].value = 5.0
        _ = c.error  # clear a stale error (moderngl rebinds a released framebuffer): only the width's own counts
        c.line_width = 2.0 if self.draws else 3.0
        if c.error != "GL_NO_ERROR":  # wide lines are invalid in forward-compatible contexts (macOS)
            c.line_width = 1.0
        vao.render(c.LINES, vertices=verts.shape[0])
        vao.render(c.POINTS, vertices=num_bone_vertices)
        c.enable(c.DEPTH_TEST)
        vao.release()

    def release(self) -> None:
        """Free the offscreen target, and the context when this renderer made it."""
        if self.target is not None:
            with self.ctx:
                self.target.release()
            self.target = None
        if self._shadow is not None:
            with self.ctx:
                self._shadow.release()
            self._shadow = None
        if self.owns_ctx:
            self.ctx.release()
            self.owns_ctx = False


def skeleton_nodes(scene: Scene) -> np.ndarray:
    """Node indices drawn as the skeleton: all skin joints, or every node when no mesh is skinned."""
    joints = {int(j) for s in scene.skins for j in s.joints}
    if not joints:
        joints = {i for i, n in enumerate(scene.nodes) if n.mesh is None}
    return np.array(sorted(joints), dtype=np.int64)


def bone_children(scene: Scene, nodes: np.ndarray) -> np.ndarray:
    """The ``nodes`` whose parent is one of ``nodes`` too: each is drawn as a bone from its parent."""
    parents = scene.parents
    member = np.zeros(len(scene.nodes), bool)
    member[nodes] = True
    children: np.ndarray = nodes[(parents[nodes] >= 0) & member[np.maximum(parents[nodes], 0)]]
    return children


def tag_nodes(scene: Scene) -> list[int]:
    """Quake 3 tags (and nodes named tag_*): drawn as small axes."""
    return [i for i, n in enumerate(scene.nodes) if n.extras.get("kind") == "md3_tag" or n.name.startswith("tag_")]


def has_skeleton(scene: Scene) -> bool:
    """Whether ``--skeleton`` draws anything: a bone between two skeleton nodes, or a tag."""
    return bone_children(scene, skeleton_nodes(scene)).size > 0 or bool(tag_nodes(scene))


def skeleton_lines(scene: Scene, world: np.ndarray, nodes: np.ndarray,
                   bounds: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, int]:
    """(L, 6) line vertices (xyz, rgb), bones first in yellow, then tag axes in red / green / blue;
    and the number of bone vertices."""
    parents = scene.parents
    child = bone_children(scene, nodes)
    pos = world[:, :3, 3]
    out = [np.zeros((0, 6))]
    if child.size:
        seg = np.empty((child.size, 2, 6))
        seg[:, 0, :3], seg[:, 1, :3] = pos[parents[child]], pos[child]
        seg[:, :, 3:] = (1.0, 0.85, 0.2)
        out.append(seg.reshape(-1, 6))
    tags = tag_nodes(scene)
    if tags:
        size = 0.08 * (float(np.linalg.norm(bounds[1] - bounds[0])) if bounds is not None else 1.0)
        axes = np.empty((len(tags), 3, 2, 6))
        for a in range(3):
            axes[:, a, 0, :3] = pos[tags]
            axes[:, a, 1, :3] = pos[tags] + size * world[tags, :3, a] / np.maximum(
                np.linalg.norm(world[tags, :3, a], axis=1, keepdims=True), 1e-12)
            axes[:, a, :, 3:] = np.eye(3)[a]
        out.append(axes.reshape(-1, 6))
    return np.concatenate(out), 2 * int(child.size)

