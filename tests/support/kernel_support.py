"""Whether the compiled kernel rumbo._kernels is in use, for the tests that compare it with numpy.

``make test`` sets ``RUMBO_REQUIRE_KERNEL=1`` when a C compiler is on PATH: the kernel must then
have been built, and a missing one fails instead of skipping.
"""

from __future__ import annotations

import os
from types import ModuleType

import pytest


def require_kernel(kernels: ModuleType | None) -> ModuleType:
    """The compiled module, or skip (fail under ``RUMBO_REQUIRE_KERNEL=1``) when rumbo runs on numpy."""
    if kernels is not None:
        return kernels
    reason = "rumbo._kernels was not built (no C compiler when rumbo was installed): numpy path only"
    if os.environ.get("RUMBO_REQUIRE_KERNEL") == "1":
        pytest.fail(reason)
    pytest.skip(reason)
