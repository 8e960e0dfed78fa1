"""``animkit view``: an interactive window (pyglet + moderngl) over the same Renderer.

Keys: space play/pause, N / P next / previous animation, + / - speed (0 resets),
Left / Right scrub one frame (Shift: ten), Home / End clip start / end, S skeleton,
L nearest vs lerp for vertex animation, C CPU vs GPU skinning, D dual quaternions vs linear blend, G ground, H help,
Q / Esc quit.  Mouse: drag to orbit, wheel (or Up / Down) to zoom.  The frame rate
and the state are drawn on screen (text rendered with Pillow into a texture).

``Viewer.run(max_frames, screenshot)`` runs a plain event loop; with
``max_frames`` it stops by itself, which is how the Xvfb test and thumbnails use it.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any

import numpy as np

from animkit.anim.playback import clip_time
from animkit.errors import AnimkitError, require
from animkit.render import shaders
from animkit.render.camera import animation_bounds, framed_camera
from animkit.render.context import OpenGLUnavailableError, window_context
from animkit.render.renderer import BACKGROUND, Renderer
from animkit.scene.model import Animation, Scene

SCRUB_STEP = 1.0 / 30.0
MAX_FPS = 120.0
HELP = ("space play/pause   N/P animation   +/- speed   Left/Right scrub   drag orbit   wheel zoom",
        "S skeleton   L nearest/lerp   C cpu/gpu skinning   D dqs/lbs   G ground   H help   Q quit")


class TextOverlay:
    """Lines of text drawn with Pillow into an RGBA texture, blended over the top-left corner."""

    def __init__(self, ctx: Any) -> None:
        self.ctx = ctx
        self.prog = ctx.program(vertex_shader=shaders.OVERLAY_VS, fragment_shader=shaders.OVERLAY_FS)
        self.buf = ctx.buffer(reserve=6 * 4 * 4, dynamic=True)
        self.vao = ctx.vertex_array(self.prog, [(self.buf, "2f 2f", "in_pos", "in_uv")])
        self.texture: Any = None
        self.text: tuple[str, ...] = ()
        self.size = (0, 0)

    def set_text(self, lines: tuple[str, ...], scale: int = 15) -> None:
        if lines == self.text:
            return
        from PIL import Image, ImageDraw

        from animkit.render.video import caption_font

        self.text = lines
        font = caption_font(scale)
        width = max(int(font.getlength(s)) for s in lines) + 16
        height = (scale + 5) * len(lines) + 10
        im = Image.new("RGBA", (width, height), (0, 0, 0, 110))
        draw = ImageDraw.Draw(im)
        for i, s in enumerate(lines):
            draw.text((8, 5 + i * (scale + 5)), s, fill=(255, 255, 255, 255), font=font)
        if self.texture is not None:
            self.texture.release()
        self.texture = self.ctx.texture(im.size, 4, im.tobytes())
        self.size = im.size

    def draw(self, viewport: tuple[int, int, int, int], margin: int = 8, bottom: bool = False) -> None:
        """Blend the text box over the top-left (or bottom-left) corner of the viewport."""
        if self.texture is None:
            return
        _, _, vw, vh = viewport
        w, h = self.size
        x0, x1 = -1 + 2 * margin / vw, -1 + 2 * (margin + w) / vw
        y1, y0 = 1 - 2 * margin / vh, 1 - 2 * (margin + h) / vh
        if bottom:
            y0, y1 = -1 + 2 * margin / vh, -1 + 2 * (margin + h) / vh
        quad = np.array([[x0, y0, 0, 1], [x1, y0, 1, 1], [x1, y1, 1, 0], [x0, y0, 0, 1], [x1, y1, 1, 0], [x0, y1, 0, 0]],
                        np.float32)
        self.buf.write(quad.tobytes())
        c = self.ctx
        c.disable(c.DEPTH_TEST)
        c.enable(c.BLEND)
        c.blend_func = c.SRC_ALPHA, c.ONE_MINUS_SRC_ALPHA
        self.texture.use(location=0)
        self.prog["u_image"].value = 0
        self.vao.render(c.TRIANGLES)
        c.disable(c.BLEND)


def _make_window(pyglet: Any, size: tuple[int, int], title: str) -> Any:
    gl = pyglet.gl
    base = {"major_version": 3, "minor_version": 3, "forward_compatible": sys.platform == "darwin",  # macOS needs it
            "double_buffer": True}
    try:  # no multisampling here: the picture is drawn offscreen (4x MSAA) and copied to the window
        return pyglet.window.Window(size[0], size[1], caption=title, resizable=True, vsync=False, config=gl.Config(**base))
    except (pyglet.window.NoSuchConfigException, gl.ContextException) as exc:
        raise OpenGLUnavailableError(f"no OpenGL 3.3 window configuration ({exc}); "
                                     "install Mesa (apt-get install libgl1-mesa-dri libgl1)") from exc


def open_window(size: tuple[int, int], title: str) -> Any:
    """A pyglet window with an OpenGL 3.3 core context, or a one-line error when there is no display."""
    pyglet = require("pyglet", "the window viewer", "view")
    pyglet.options["shadow_window"] = False
    try:
        importlib.import_module("pyglet.window")  # not `import pyglet.window`: that rebinds the name require() gave
        displays = getattr(pyglet, "display", None) or pyglet.canvas  # pyglet 2.1 / 2.0
        displays.get_display()
    except Exception as exc:
        raise AnimkitError(f"no display for a window ({' '.join(str(exc).split())}); "
                           "set DISPLAY, run under xvfb-run, or use `animkit render` for files") from exc
    return _make_window(pyglet, size, title)


class Viewer:
    """Plays the animations of one scene in a window."""

    def __init__(self, scene: Scene, animations: list[Animation], size: tuple[int, int] = (960, 720), *,
                 skinning: str = "gpu", textures: dict[int, np.ndarray] | None = None, title: str = "animkit",
                 start_index: int = 0, speed: float = 1.0, method: str = "lbs", shadow: bool = True,
                 background: tuple[float, float, float] | None = None, camera: dict[str, float] | None = None) -> None:
        self.window = open_window(size, title)
        self.ctx = window_context()
        self.scene, self.animations = scene, animations
        software = any(n in self.ctx.info.get("GL_RENDERER", "").lower() for n in ("llvmpipe", "softpipe", "swiftshader"))
        self.renderer = Renderer(scene, self.window.get_framebuffer_size(), ctx=self.ctx, skinning=skinning,
                                 textures=textures, samples=0 if software else 4, method=method,  # MSAA halves a CPU rasteriser
                                 background=BACKGROUND if background is None else background)
        self.shadow = shadow
        self.hud, self.help = TextOverlay(self.ctx), TextOverlay(self.ctx)
        self.index, self.speed, self.clock, self.playing = start_index, speed, 0.0, True
        self.skeleton, self.ground, self.show_help = self.renderer.skeleton_only, True, True
        self.morph_mode = "source"
        camera = dict(camera or {})  # framed_camera keywords: the start of the orbit
        self.azimuth, self.elevation = camera.pop("azimuth", 20.0), camera.pop("elevation", 12.0)
        self.zoom, self.camera = 1.0, camera
        self._bounds: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.fps, self._fps_frames, self._fps_since = 0.0, 0, time.perf_counter()
        self.window.push_handlers(on_key_press=self.on_key_press, on_mouse_drag=self.on_mouse_drag,
                                  on_mouse_scroll=self.on_mouse_scroll)

    # -- state --------------------------------------------------------------------------------

    @property
    def animation(self) -> Animation | None:
        return self.animations[self.index] if self.animations else None

    @property
    def duration(self) -> float:
        a = self.animation
        return 0.0 if a is None else a.duration - a.start

    def clip_seconds(self) -> float:
        a = self.animation
        return 0.0 if a is None else float(clip_time(self.clock, self.duration, "loop", 1.0, a.start))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        if self.index not in self._bounds:
            self._bounds[self.index] = animation_bounds(self.scene, self.animation, samples=24)
        return self._bounds[self.index]

    def morph_label(self) -> str:
        has_morph = any(m.num_morph_targets for m in self.scene.meshes)
        return "-" if not has_morph else {"source": "as stored", "nearest": "nearest frame", "lerp": "lerp"}[self.morph_mode]

    # -- input --------------------------------------------------------------------------------

    def on_key_press(self, symbol: int, modifiers: int) -> None:
        from pyglet.window import key

        step = SCRUB_STEP * (10 if modifiers & key.MOD_SHIFT else 1)
        actions = {
            key.SPACE: lambda: setattr(self, "playing", not self.playing),
            key.N: lambda: self.select(self.index + 1), key.PAGEDOWN: lambda: self.select(self.index + 1),
            key.P: lambda: self.select(self.index - 1), key.PAGEUP: lambda: self.select(self.index - 1),
            key.PLUS: lambda: self.scale_speed(1.25), key.EQUAL: lambda: self.scale_speed(1.25),
            key.NUM_ADD: lambda: self.scale_speed(1.25), key.MINUS: lambda: self.scale_speed(0.8),
            key.NUM_SUBTRACT: lambda: self.scale_speed(0.8), key._0: lambda: setattr(self, "speed", 1.0),
            key.RIGHT: lambda: self.scrub(step), key.LEFT: lambda: self.scrub(-step),
            key.HOME: lambda: setattr(self, "clock", 0.0), key.END: lambda: setattr(self, "clock", self.duration - 1e-6),
            key.UP: lambda: setattr(self, "zoom", self.zoom * 1.1), key.DOWN: lambda: setattr(self, "zoom", self.zoom / 1.1),
            key.S: lambda: setattr(self, "skeleton", not self.skeleton), key.G: lambda: setattr(self, "ground", not self.ground),
            key.L: self.toggle_morph, key.C: self.toggle_skinning, key.D: self.toggle_method,
            key.H: lambda: setattr(self, "show_help", not self.show_help),
            key.Q: self.window.close, key.ESCAPE: self.window.close,
        }
        if symbol in actions:
            actions[symbol]()

    def on_mouse_drag(self, x: int, y: int, dx: int, dy: int, buttons: int, modifiers: int) -> None:
        self.azimuth -= 0.4 * dx
        self.elevation = float(np.clip(self.elevation - 0.3 * dy, -80.0, 80.0))

    def on_mouse_scroll(self, x: int, y: int, scroll_x: float, scroll_y: float) -> None:
        self.zoom = float(np.clip(self.zoom * 1.1 ** scroll_y, 0.1, 20.0))

    def select(self, index: int) -> None:
        if self.animations:
            self.index = index % len(self.animations)
            self.clock = 0.0

    def scale_speed(self, factor: float) -> None:
        self.speed = float(np.clip(self.speed * factor, 1 / 64, 64.0))

    def scrub(self, seconds: float) -> None:
        self.playing = False
        self.clock = float(np.clip(self.clip_seconds() - (self.animation.start if self.animation else 0) + seconds,
                                   0.0, max(self.duration - 1e-6, 0.0)))

    def toggle_morph(self) -> None:
        self.morph_mode = "lerp" if self.morph_mode == "nearest" else "nearest"

    def toggle_skinning(self) -> None:
        self.renderer.skinning = "cpu" if self.renderer.skinning == "gpu" else "gpu"

    def toggle_method(self) -> None:
        self.renderer.method = "lbs" if self.renderer.method == "dqs" else "dqs"

    # -- loop ---------------------------------------------------------------------------------

    def hud_lines(self) -> tuple[str, ...]:
        a = self.animation
        name = "rest pose" if a is None else f"{a.name} ({self.index + 1}/{len(self.animations)})"
        lines = (f"{self.fps:5.1f} fps   {name}   t {self.clip_seconds():.2f}/{self.duration:.2f} s   "
                 f"speed x{self.speed:.2f}   {'playing' if self.playing else 'paused'}",
                 f"skinning {self.renderer.skinning} {self.renderer.method}   skeleton {'on' if self.skeleton else 'off'}   "
                 f"vertex animation {self.morph_label()}")
        return lines

    def draw(self) -> None:
        width, height = self.window.get_framebuffer_size()
        viewport = (0, 0, max(width, 1), max(height, 1))
        self.renderer.resize(viewport[2:])
        target = self.renderer.target
        assert target is not None  # resize made it
        target.use()
        lo, hi = self.bounds()
        cam = framed_camera(lo, hi, "orbit", viewport[2] / viewport[3], azimuth=self.azimuth,
                            elevation=self.elevation, zoom=self.zoom, **self.camera)
        frame = self.renderer.frame(self.animation, self.clip_seconds(), self.morph_mode)
        self.renderer.draw(frame, cam, viewport, skeleton=self.skeleton, ground=self.ground, bounds=(lo, hi),
                           shadow=self.shadow)
        picture = target.resolve()
        picture.use()
        self.hud.set_text(self.hud_lines())
        self.hud.draw(viewport)
        if self.show_help:
            self.help.set_text(HELP, scale=13)
            self.help.draw(viewport, bottom=True)
        self.ctx.copy_framebuffer(self.ctx.screen, picture)

    def screenshot(self) -> np.ndarray:
        """(H, W, 3) uint8 of the last drawn picture with its text, as copied to the window; row 0 at the top."""
        width, height = self.renderer.size
        assert self.renderer.target is not None  # draw made it
        data = np.frombuffer(self.renderer.target.resolved.read(components=3, alignment=1), np.uint8)
        return data.reshape(height, width, 3)[::-1].copy()

    def run(self, max_frames: int | None = None, screenshot: str | None = None) -> int:
        """Event loop; returns the number of frames drawn.  ``screenshot`` saves the last frame (PNG)."""
        self.bounds()  # the framing of the first clip (evaluates it on the CPU) before the clock starts
        last = self._fps_since = time.perf_counter()
        frames = 0
        image = None
        while not self.window.has_exit:
            now = time.perf_counter()
            dt, last = now - last, now
            self.window.dispatch_events()
            if self.window.has_exit:
                break
            if self.playing:
                self.clock += dt * self.speed
            self.draw()
            frames += 1
            if frames > 2:  # the first two frames include one-off set-up
                self._count_fps(now, dt)
            if max_frames is not None and frames >= max_frames:
                image = self.screenshot() if screenshot else None
                self.window.flip()
                break
            self.window.flip()
            spare = 1.0 / MAX_FPS - (time.perf_counter() - now)
            if spare > 0:
                time.sleep(spare)
        _ = self.ctx.error  # clear a pending GL error so pyglet's checks on close do not trip on it
        if image is not None and screenshot is not None:
            from PIL import Image

            Image.fromarray(image).save(screenshot)
        self.window.close()
        return frames

    def _count_fps(self, now: float, dt: float) -> None:
        self._fps_frames += 1
        if self.fps == 0.0 and dt > 0:
            self.fps = 1.0 / dt  # until the first half-second window is complete
        if now - self._fps_since >= 0.5:
            self.fps = self._fps_frames / (now - self._fps_since)
            self._fps_frames, self._fps_since = 0, now
