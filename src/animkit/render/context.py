"""OpenGL contexts for rendering: offscreen (EGL, no display needed) or the current window's.

``offscreen_context()`` tries a standalone EGL context first (works on headless
servers with Mesa's llvmpipe, and on GPUs with an EGL driver), then the
platform default (GLX / WGL / CGL).  OpenGL 3.3 core is required.  When none
can be made, ``OpenGLUnavailableError`` says in one line which system packages
to install; a missing ``moderngl`` raises ``MissingDependencyError`` with the
pip hint, so rendering stays an optional extra.
"""

from __future__ import annotations

import os
from typing import Any

from animkit.errors import AnimkitError, require

REQUIRED_VERSION = 330
APT_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri libgl1"
_INSTALL_HINT = f"install the system OpenGL/EGL libraries (Debian/Ubuntu: apt-get install {APT_PACKAGES})"


class OpenGLUnavailableError(AnimkitError):
    """No usable OpenGL 3.3 context could be created; the message names the packages to install."""


def moderngl_module() -> Any:
    """The ``moderngl`` module, or MissingDependencyError naming ``animkit[render]``."""
    return require("moderngl", "rendering", "render")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return (text[:160] + "...") if len(text) > 160 else text or type(exc).__name__


def offscreen_context(backend: str | None = None) -> Any:
    """A standalone moderngl context (no window), OpenGL >= 3.3 core.

    backend : "egl", "default" (the platform's standalone path) or None for
    $ANIMKIT_GL_BACKEND, else EGL first and then the default.
    """
    moderngl = moderngl_module()
    wanted = backend or os.environ.get("ANIMKIT_GL_BACKEND")
    order = [wanted] if wanted else ["egl", "default"]
    failures: list[str] = []
    for name in order:
        try:
            if name == "egl":
                ctx = moderngl.create_context(standalone=True, require=REQUIRED_VERSION, backend="egl")
            else:
                ctx = moderngl.create_context(standalone=True, require=REQUIRED_VERSION)
        except Exception as exc:
            failures.append(f"{name}: {_one_line(exc)}")
            continue
        return ctx
    raise OpenGLUnavailableError(f"no usable OpenGL {REQUIRED_VERSION // 100}.{REQUIRED_VERSION % 100 // 10} "
                                 f"for offscreen rendering ({'; '.join(failures)}); {_INSTALL_HINT}")


def window_context() -> Any:
    """The moderngl context of the window whose OpenGL context is current."""
    moderngl = moderngl_module()
    try:
        return moderngl.create_context(require=REQUIRED_VERSION)
    except Exception as exc:
        raise OpenGLUnavailableError(f"the window has no usable OpenGL 3.3 ({_one_line(exc)}); {_INSTALL_HINT}") from exc


def unavailable_reason() -> str | None:
    """None when an offscreen context can be created, else the one-line reason (for test skips)."""
    try:
        ctx = offscreen_context()
    except (OpenGLUnavailableError, ImportError) as exc:
        return str(exc)
    ctx.release()
    return None


def describe(ctx: Any) -> str:
    """'renderer, version' of a context, for reports."""
    info = ctx.info
    return f"{info.get('GL_RENDERER', '?')}, {info.get('GL_VERSION', '?')}"
