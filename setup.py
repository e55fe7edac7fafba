"""Build the optional compiled kernel (rumbo._kernels); everything else is in pyproject.toml.

``optional=True``: without a working C compiler the build warns and rumbo runs on its
numpy path (``rumbo.fit.accumulate.KERNEL`` tells which one is in use).
"""

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


class BuildKernels(build_ext):
    """GCC/Clang flags where the compiler takes them (MSVC keeps its defaults)."""

    def build_extensions(self):
        if self.compiler.compiler_type == "unix":
            for extension in self.extensions:
                # sqrt need not set errno, nor may a division trap (rumbo sets no FP traps):
                # the heading loop then vectorises; neither flag changes a computed value.
                extension.extra_compile_args = ["-O3", "-fno-math-errno", "-fno-trapping-math"]
        super().build_extensions()


setup(
    ext_modules=[Extension("rumbo._kernels", ["src/rumbo/_kernels.c"], optional=True)],
    cmdclass={"build_ext": BuildKernels},
)
