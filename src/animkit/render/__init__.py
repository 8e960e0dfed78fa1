"""Rendering with moderngl (optional extra ``animkit[render]``): offscreen via EGL, or in a window.

The renderer draws ``Frame``s and never reads files; ``textures`` reads texture
images and ``video`` writes PNG / GIF / MP4.  Nothing here imports moderngl
until a context is made, so ``import animkit.render`` is free.

    >>> from animkit.render import render_image
    >>> image = render_image(scene, "walk", 0.5, size=(256, 256))   # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.render.camera import Camera, animation_bounds, framed_camera
from animkit.render.context import OpenGLUnavailableError, offscreen_context
from animkit.scene.model import Animation, Scene


def render_image(scene: Scene, animation: Animation | str | int | None = None, time: float = 0.0, *,
                 size: tuple[int, int] = (512, 512), view: str = "front", skeleton: bool = False,
                 skinning: str = "gpu", ground: bool = True, textures: bool = True, model_path: str | None = None,
                 method: str = "lbs", background: tuple[float, float, float] | None = None,
                 transparent: bool = False, shadow: bool = False, **camera: Any) -> np.ndarray:
    """(H, W, 3) uint8 picture of ``scene`` at clip time ``time``, framed on the whole clip.

    model_path : the file the scene came from, to find textures given relative to it;
    skinning : "gpu" or "cpu" (where); method : "lbs" or "dqs" (dual quaternions);
    background : RGB in 0..1; transparent : (H, W, 4) RGBA with alpha 0 where nothing is drawn;
    shadow : a soft contact shadow on the floor plane; camera : ``framed_camera``'s
    azimuth, elevation, fov_y, zoom, distance.
    """
    from animkit.anim.frame import resolve_animation
    from animkit.render.renderer import Renderer
    from animkit.render.textures import load_textures

    anim = resolve_animation(scene, animation)
    from animkit.render.renderer import BACKGROUND

    renderer = Renderer(scene, size, skinning=skinning, textures=load_textures(scene, model_path) if textures else None,
                        method=method, background=BACKGROUND if background is None else background,
                        transparent=transparent)
    try:
        bounds = animation_bounds(scene, anim)
        cam = framed_camera(*bounds, view, size[0] / size[1], **camera)
        return renderer.render(renderer.frame(anim, time), cam, skeleton=skeleton, ground=ground, bounds=bounds,
                               shadow=shadow)
    finally:
        renderer.release()


__all__ = ["Camera", "OpenGLUnavailableError", "animation_bounds", "framed_camera", "offscreen_context", "render_image"]
