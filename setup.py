"""Build the optional compiled kernel (rumbo._kernels); everything else is in pyproject.toml.

``optional=True``: without a working C compiler the build warns and rumbo runs on its
numpy path (``rumbo.fit.accumulate.KERNEL`` tells which one is in use).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("rumbo._kernels", ["src/rumbo/_kernels.c"], optional=True, extra_compile_args=["-O3"])])
