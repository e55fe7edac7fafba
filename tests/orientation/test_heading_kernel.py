"""The compiled heading kernel (rumbo._kernels.heading) on its own: the layouts it refuses.
Against the numpy path, its oracle: tests/test_implementations.py."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import heading as heading_module

from support.kernel_support import require_kernel


def test_kernel_refuses_other_layouts():
    compiled = require_kernel(heading_module._kernels)
    a = np.zeros((4, 3))
    with pytest.raises(ValueError, match="N x 3"):
        compiled.heading(a, a, np.empty(5), 1.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 1.0)
    with pytest.raises(ValueError, match="float64"):
        compiled.heading(a.astype(np.float32), a, np.empty(4), 1.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 1.0)
