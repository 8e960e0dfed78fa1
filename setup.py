"""Build of animkit's compiled code: the runtime kernels (``animkit._native``), the text .x
tokenizer (``animkit.io.x._xtext``), the binary FBX record walk (``animkit.io.fbx._fbxbin``) and
runs of plain decimals in text (``animkit.io._numtext``), plain C through the buffer protocol.

The extension is optional: without a C compiler (or Python's headers) the install still
succeeds and animkit runs its NumPy code, saying so once with a warning.  OpenMP is used
when the compiler accepts ``-fopenmp`` (threads for crowds and large meshes).  The build is
portable (no ``-march=native``) unless ``ANIMKIT_NATIVE_ARCH=1`` is set at install time.
"""

from __future__ import annotations

import os
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


class OptionalBuildExt(build_ext):
    """build_ext that adds OpenMP when the compiler has it and never fails the install."""

    def build_extension(self, ext: Extension) -> None:
        flags = [] if self.compiler.compiler_type == "msvc" else ["-O3", "-g0", "-fno-math-errno", "-std=c11"]
        if os.environ.get("ANIMKIT_NATIVE_ARCH", "") == "1":
            flags.append("-march=native")
        omp = self._openmp_flags()
        ext.extra_compile_args = [*flags, *omp[0]]
        ext.extra_link_args = list(omp[1])
        if ext.name == "animkit.io.fbx._fbxbin" and self._links("#include <zlib.h>\nint main(void) { return !zlibVersion(); }\n",
                                                                ["z"]):
            ext.define_macros = [*ext.define_macros, ("ANIMKIT_ZLIB", "1")]  # zlib arrays inflated in C
            ext.libraries = [*ext.libraries, "z"]
        try:
            super().build_extension(ext)
        except Exception as exc:  # noqa: BLE001 - any build failure leaves the NumPy path
            print(f"animkit: building {ext.name} failed ({exc}); the NumPy fallback will be used", file=sys.stderr)

    def _links(self, source: str, libraries: list[str]) -> bool:
        """Whether a test program of ``source`` compiles and links with ``libraries``."""
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "probe.c")
            with open(src, "w") as f:
                f.write(source)
            try:
                objs = self.compiler.compile([src], output_dir=tmp)
                self.compiler.link_executable(objs, os.path.join(tmp, "probe"), libraries=libraries)
            except Exception:  # noqa: BLE001 - not there: the code built without it
                return False
        return True

    def _openmp_flags(self) -> tuple[list[str], list[str]]:
        """(compile, link) flags for OpenMP, or ([], []) when a test compile fails."""
        if self.compiler.compiler_type == "msvc":
            return ["/openmp"], []
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "omp.c")
            with open(src, "w") as f:
                f.write("#include <omp.h>\nint main(void) { return omp_get_max_threads() < 1; }\n")
            try:
                objs = self.compiler.compile([src], output_dir=tmp, extra_postargs=["-fopenmp"])
                self.compiler.link_executable(objs, os.path.join(tmp, "omp"), extra_postargs=["-fopenmp"])
            except Exception:  # noqa: BLE001 - no OpenMP: serial kernels
                return [], []
        return ["-fopenmp"], ["-fopenmp"]


setup(
    ext_modules=[
        Extension("animkit._native", ["src/animkit/_native.c"], optional=True),
        Extension("animkit.io.x._xtext", ["src/animkit/io/x/_xtext.c"], optional=True),  # the text .x tokenizer
        Extension("animkit.io.fbx._fbxbin", ["src/animkit/io/fbx/_fbxbin.c"], optional=True),  # binary FBX records
        Extension("animkit.io._numtext", ["src/animkit/io/_numtext.c"], optional=True),  # plain decimal runs
    ],
    cmdclass={"build_ext": OptionalBuildExt},
)
