"""An OpenGL context without a display: moderngl's standalone context through EGL (Mesa llvmpipe works).

The default GLX backend needs an X server, so headless code always asks for EGL first; a desktop without EGL
falls back to the platform default. Failure is one clear :class:`ViewerError` saying what to install.
"""
from __future__ import annotations

import moderngl

from .errors import ViewerError

_HINT = ("install the EGL and GL libraries (Debian/Ubuntu: apt-get install libegl1 libgl1) "
         "or run where a GPU driver is present")


def create_context(backend: str | None = "egl") -> moderngl.Context:
    """A standalone OpenGL >= 3.3 context; ``backend`` "egl" (headless, the default) or None (platform)."""
    errors = []
    for b in ([backend, None] if backend else [None]):
        try:
            kw = {"backend": b} if b else {}
            return moderngl.create_standalone_context(require=330, **kw)
        except Exception as e:  # moderngl raises plain Exception subclasses from glcontext
            errors.append(f"{b or 'default'}: {e}")
    raise ViewerError(f"no OpenGL context ({'; '.join(errors)}); {_HINT}")


def renderer_string(ctx: moderngl.Context) -> str:
    """e.g. "llvmpipe (LLVM 15.0.6, 256 bits) / OpenGL 4.5 (Core Profile) Mesa 22.3.6"."""
    info = ctx.info
    return f"{info.get('GL_RENDERER', '?')} / OpenGL {info.get('GL_VERSION', '?')}"
