"""Images and videos of animations: PNG, GIF (Pillow), MP4 (imageio-ffmpeg, H.264).

``render_to_file(panels, out, times)`` renders one or more panels (scene, clip,
label) side by side at each time and streams the frames to a writer chosen by
the extension; a rich progress bar shows video progress.  ``.png`` with one time
writes one image, with several it writes ``name_0000.png``, ``name_0001.png`` ...
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import require
from animkit.io.atomic import Outputs
from animkit.render.camera import VIEW_AZIMUTH, animation_bounds, framed_camera
from animkit.render.context import offscreen_context
from animkit.render.renderer import BACKGROUND, Renderer
from animkit.render.textures import load_textures
from animkit.scene.model import Animation, Scene

FORMATS = (".png", ".gif", ".mp4")


@dataclass
class Panel:
    """One view in the picture: a scene, the clip it plays, a caption and the file it came from (for textures)."""

    scene: Scene
    animation: Animation | str | int | None = None
    label: str = ""
    model_path: str | None = None


def check_output(out: str | os.PathLike[str], force: bool = False) -> Path:
    """The output path, refused when it exists (without ``force``) or has an unknown extension."""
    path = Path(out)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"{path}: the output must end in {', '.join(FORMATS)}")
    if path.exists() and not force:
        raise FileExistsError(f"{path} exists; pass --force to overwrite it")
    return path


class _Writer:
    """Streams (H, W, 3) uint8 frames (PNGs also (H, W, 4) RGBA) to PNG(s), GIF or MP4."""

    def __init__(self, path: Path, fps: float, count: int, size: tuple[int, int], force: bool = False) -> None:
        self.path, self.fps, self.count, self.kind = path, fps, count, path.suffix.lower()
        self.outputs = Outputs(overwrite=force)  # temporaries, renamed into place by finish(), removed by abort()
        for target in self.targets():
            self.outputs.check(target)  # every name refused before a frame is written
        self.gif: list[Any] = []
        self.index = 0
        self.mp4 = None
        if self.kind == ".mp4" and (size[0] % 2 or size[1] % 2):
            raise ValueError(f"MP4 (H.264, yuv420p) needs an even width and height, got {size[0]}x{size[1]}")
        self.tmp = None if self.kind == ".png" and count > 1 else self.outputs.reserve(path)
        if self.kind == ".mp4":
            try:
                ffmpeg = require("imageio_ffmpeg", "MP4 output", "render")
                self.mp4 = ffmpeg.write_frames(str(self.tmp), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                               quality=7, macro_block_size=1, ffmpeg_log_level="error")
                self.mp4.send(None)
            except BaseException:
                self.abort()
                raise

    def append(self, image: np.ndarray) -> None:
        if self.mp4 is not None:
            self.mp4.send(np.ascontiguousarray(image))
        elif self.kind == ".gif":
            self.gif.append(_pil().fromarray(image).quantize(colors=255, method=2, dither=0))
        else:
            target = self.tmp if self.tmp is not None else self.outputs.reserve(self.numbered(self.index))
            _pil().fromarray(image).save(target, optimize=True)
        self.index += 1

    def targets(self) -> list[Path]:
        """Every file this writer will make."""
        return [self.numbered(i) for i in range(self.count)] if self.kind == ".png" and self.count > 1 else [self.path]

    def numbered(self, index: int) -> Path:
        """name_0000.png ... for a PNG sequence."""
        return self.path.with_name(f"{self.path.stem}_{index:04d}.png")

    def files(self) -> list[Path]:
        """The files written: the one output, or every numbered PNG."""
        if self.kind == ".png" and self.count > 1:
            return [self.numbered(i) for i in range(self.index)]
        return [self.path] if self.index else []

    def finish(self) -> None:
        """Close the encoders and move every file into place."""
        if self.mp4 is not None:
            self.mp4.close()
            self.mp4 = None
        elif self.gif:
            self.gif[0].save(self.tmp, save_all=True, append_images=self.gif[1:], loop=0,
                             duration=max(int(round(1000.0 / self.fps)), 20), disposal=1)
        self.outputs.commit()

    def abort(self) -> None:
        """Stop (after an error or Ctrl-C): nothing of this output is left, what existed is untouched."""
        if self.mp4 is not None:
            with contextlib.suppress(Exception):
                self.mp4.close()
            self.mp4 = None
        self.outputs.discard()


def _pil() -> Any:
    return require("PIL.Image", "image output", "render")


def caption_font(size: int) -> Any:
    """Pillow's default font at ``size`` pixels (a fixed small bitmap font before Pillow 10.1)."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:
        return ImageFont.load_default()


def caption(image: np.ndarray, text: str) -> np.ndarray:
    """The image with ``text`` written in its top-left corner (Pillow's default font)."""
    if not text:
        return image
    pil = _pil()
    from PIL import ImageDraw

    im = pil.fromarray(image)
    draw = ImageDraw.Draw(im)
    font = caption_font(max(12, image.shape[0] // 28))
    draw.text((10, 8), text, fill=(235, 235, 235), font=font, stroke_width=2, stroke_fill=(20, 20, 20))
    return np.asarray(im)


def render_to_file(
    panels: Sequence[Panel], out: str | os.PathLike[str], times: np.ndarray | Sequence[float], *,
    size: tuple[int, int] = (512, 512),
    fps: float = 30.0, view: str = "front", skeleton: bool = False, skinning: str = "gpu", ground: bool = True,
    force: bool = False, on_frame: Callable[[], None] | None = None, textures: bool = True, method: str = "lbs",
    background: tuple[float, float, float] = BACKGROUND, transparent: bool = False, shadow: bool = False,
    camera: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Render ``panels`` side by side (each ``size``) at clip ``times`` (seconds) into ``out``.

    background : RGB in 0..1; transparent : PNG only, RGBA with alpha 0 where nothing is drawn;
    shadow : a soft contact shadow on the floor plane; camera : ``framed_camera`` keywords
    (azimuth, elevation, fov_y, distance; with ``view="orbit"`` the turn starts at ``azimuth``).
    Returns a small report: path, files (what was written: ``[path]``, or each numbered PNG), frames,
    seconds, frames per second achieved.  ``on_frame()`` is called as each frame is written (progress).
    """
    import time as clock

    path = check_output(out, force)
    if transparent and path.suffix.lower() != ".png":
        raise ValueError(f"{path}: a transparent background needs PNG output (GIF and MP4 have no alpha here)")
    framing: dict[str, Any] = dict(camera or {})
    turn_from = framing.pop("azimuth", None)
    times = np.atleast_1d(np.asarray(times, dtype=np.float64))
    if times.size == 0:
        raise ValueError("render: no times to render")
    width, height = size[0] * len(panels), size[1]
    writer = _Writer(path, fps, int(times.size), (width, height), force)
    views = []
    ctx = None
    try:  # a renderer that fails to build still closes the writer and frees the others
        ctx = offscreen_context()
        for p in panels:
            images = load_textures(p.scene, p.model_path) if textures else None
            renderer = Renderer(p.scene, size, skinning=skinning, textures=images, ctx=ctx, method=method,
                                background=background, transparent=transparent)
            bounds = animation_bounds(p.scene, p.animation, start=float(times.min()), end=float(times.max()))
            views.append((p, renderer, bounds))
        started = clock.perf_counter()
        for k, t in enumerate(times):
            pictures = []
            for p, renderer, bounds in views:
                az = turn_from
                if view == "orbit":  # once around
                    az = (VIEW_AZIMUTH["orbit"] if turn_from is None else turn_from) + 360.0 * k / max(times.size - 1, 1)
                cam = framed_camera(*bounds, view, size[0] / size[1], azimuth=az, **framing)
                img = renderer.render(renderer.frame(p.animation, float(t)), cam, skeleton=skeleton,
                                      ground=ground, bounds=bounds, shadow=shadow)
                pictures.append(caption(img, p.label))
            writer.append(np.concatenate(pictures, axis=1) if len(pictures) > 1 else pictures[0])
            if on_frame is not None:
                on_frame()
        writer.finish()
    except BaseException:  # any error or Ctrl-C: no half-written video or frame run stays
        writer.abort()
        raise
    finally:
        for _, renderer, _ in views:
            renderer.release()
        if ctx is not None:
            ctx.release()
    seconds = clock.perf_counter() - started
    return {"path": str(path), "files": [str(f) for f in writer.files()], "frames": int(times.size), "seconds": seconds,
            "frames_per_second": times.size / seconds if seconds > 0 else float("inf"), "size": [width, height]}


def clip_times(animation: Animation | None, fps: float, start: float | None = None, end: float | None = None) -> np.ndarray:
    """Times from start to end (default: the clip) at ``fps`` frames per second, end included."""
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    t0 = start if start is not None else (animation.start if animation is not None else 0.0)
    t1 = end if end is not None else (animation.duration if animation is not None else t0)
    if t1 < t0:
        raise ValueError(f"--end {t1} is before --start {t0}")
    count = int(np.floor((t1 - t0) * fps + 1e-9)) + 1
    return t0 + np.arange(count) / fps


def write_demo_video(out_dir: str | os.PathLike[str], scene: Scene, animation: Animation, baked: Scene, *,
                     fps: float = 30.0, seconds: float = 3.0, size: tuple[int, int] = (320, 320), force: bool = False,
                     name: str = "skeletal_vs_baked.mp4") -> Path | None:
    """Side-by-side MP4 of skeletal playback (left) and the baked vertex animation (right), looping the clip.

    Returns the path, or None (with a warning) when rendering is not available here.
    """
    import warnings

    from animkit.errors import MissingDependencyError
    from animkit.render.context import OpenGLUnavailableError

    baked_clip = baked.animations[0] if baked.animations else None
    count = max(int(round(seconds * fps)), 2)
    times = np.mod(np.arange(count) / fps, max(animation.duration, 1e-9)) + animation.start
    panels = [Panel(scene, animation, "skeletal"), Panel(baked, baked_clip, "baked (explicit)")]
    try:
        report = render_to_file(panels, Path(out_dir) / name, times, size=size, fps=fps, view="orbit",
                                force=force, shadow=True)
    except (MissingDependencyError, OpenGLUnavailableError) as exc:
        warnings.warn(f"demo video not written: {exc}", stacklevel=2)
        return None
    return Path(report["path"])
