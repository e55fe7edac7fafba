"""uQuad raw logs: the gyroscope counts become SensorLog.gyroscope in rad/s (ITG-3200)."""

from __future__ import annotations

import numpy as np

from rumbo.io import read_log
from rumbo.io.formats.uquad import GYROSCOPE_LSB_PER_DPS


def test_gyroscope_counts_to_radians_per_second(tmp_path):
    counts = np.array([[14, -29, 1438], [0, 0, -14375], [287, 0, 0]])
    lines = [
        "\t".join(["A", "10000", "1", "2", "250", *map(str, row), "-120", "33", "410", "215", "101325", "Z"])
        for row in counts
    ]
    path = tmp_path / "uquad.log"
    path.write_text("\n".join(lines) + "\n")
    log = read_log(path)
    # The ITG-3200 datasheet: 14.375 LSB per °/s at its full scale of ±2000 °/s.
    assert GYROSCOPE_LSB_PER_DPS == 14.375
    np.testing.assert_allclose(log.gyroscope, np.radians(counts / 14.375), rtol=1e-15)
    np.testing.assert_allclose(np.degrees(log.gyroscope[1, 2]), -1000.0, rtol=1e-15)
    assert not {"gx", "gy", "gz"} & set(log.extra) and {"temperature", "pressure"} <= set(log.extra)
    assert any("ITG-3200" in note for note in log.notes) and log.metadata["format"] == "uquad"
