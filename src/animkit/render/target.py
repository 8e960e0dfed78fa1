"""The offscreen framebuffer a Renderer draws into: 4x multisampled colour + depth, resolved for reading.

Read back as (H, W, 3) uint8, or with alpha as (H, W, 4) straight (un-premultiplied)
RGBA: a picture cleared to (0, 0, 0, 0) and resolved from several samples holds
colour times coverage, so ``unpremultiply`` divides it back out.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class OffscreenTarget:
    """A multisampled colour + depth framebuffer and its resolved copy for reading."""

    def __init__(self, ctx: Any, size: tuple[int, int], samples: int = 4) -> None:
        self.ctx, self.size = ctx, (int(size[0]), int(size[1]))
        samples = min(samples, ctx.max_samples) if samples > 1 else 0
        self.msaa = ctx.framebuffer([ctx.renderbuffer(self.size, 4, samples=samples)],
                                    ctx.depth_renderbuffer(self.size, samples=samples))
        self.resolved = ctx.framebuffer([ctx.renderbuffer(self.size, 4)]) if samples else self.msaa

    def use(self) -> None:
        self.msaa.use()

    def resolve(self) -> Any:
        """Resolve the multisampled picture; returns the single-sampled framebuffer holding it."""
        if self.resolved is not self.msaa:
            self.ctx.copy_framebuffer(self.resolved, self.msaa)
        return self.resolved

    def read(self, alpha: bool = False) -> np.ndarray:
        """(H, W, 3) uint8, row 0 at the top; ``alpha``: (H, W, 4), the colour un-premultiplied."""
        self.resolve()
        w, h = self.size
        k = 4 if alpha else 3
        data = np.frombuffer(self.resolved.read(components=k, alignment=1), dtype=np.uint8).reshape(h, w, k)[::-1]
        return unpremultiply(data) if alpha else data.copy()

    def release(self) -> None:
        for fbo in {id(self.msaa): self.msaa, id(self.resolved): self.resolved}.values():
            for att in (*fbo.color_attachments, fbo.depth_attachment):
                if att is not None:
                    att.release()
            fbo.release()


def unpremultiply(rgba: np.ndarray) -> np.ndarray:
    """(H, W, 4) uint8 premultiplied (what blending over a clear (0, 0, 0, 0) and MSAA resolving give) -> straight."""
    a = rgba[..., 3:].astype(np.float32)
    rgb = np.where(a > 0, rgba[..., :3] * (255.0 / np.maximum(a, 1.0)), 0.0)
    return np.concatenate([np.clip(np.round(rgb), 0, 255).astype(np.uint8), rgba[..., 3:]], axis=-1)
