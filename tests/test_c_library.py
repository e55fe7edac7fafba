"""The C library run from Python: its vector tests, the 10⁵-sample acceptance run of the
online calibrator against the float64 fit, and the examples against the Python reference."""

from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from rumbo.fit import EllipsoidCalibrator
from rumbo.model import Calibration
from rumbo.orientation.attitude import triad
from rumbo.orientation.heading import tilt_compensated, true_heading
from rumbo.sim import Magnetometer, simulate_recording

from support.c_support import C_DIR, build


@pytest.fixture(scope="module")
def programs(tmp_path_factory):
    directory = tmp_path_factory.mktemp("c")
    return {
        "tests": build(
            [C_DIR / "tests" / "RumboTests.c", C_DIR / "tests" / "RumboVectorChecks.c"], directory / "RumboTests"
        ),
        "online": build([C_DIR / "examples" / "OnlineCalibration.c"], directory / "OnlineCalibration"),
        "heading": build([C_DIR / "examples" / "Heading.c"], directory / "Heading"),
    }


def test_c_tests_pass_every_vector(programs):
    completed = subprocess.run([programs["tests"]], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stdout
    assert ", 0 failures" in completed.stdout


def _run_online(program, samples: np.ndarray, field_strength: float) -> dict:
    text = "\n".join(f"{x!r} {y!r} {z!r}" for x, y, z in samples.tolist())
    completed = subprocess.run([program, repr(field_strength)], input=text, capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    return json.loads(completed.stdout)


def test_online_calibrator_matches_the_float64_fit_on_1e5_samples(programs):
    # The acceptance: fed 10⁵ simulated samples, the float C calibrator's offsets are
    # within 0.1 % of the field magnitude of Python's double-precision fit on the same samples.
    sensor = Magnetometer(
        hard_iron=[-310.0, 145.0, 520.0],
        scale=[1.15, 0.9, 1.05],
        nonorthogonality_deg=[1.5, -2.0, 0.7],
        noise=0.8,
        gain=10.0,
        quantise=True,
    )
    samples = simulate_recording(sensor, n=100_000, attitude="sphere", seed=8).magnetometer.astype(np.float32)
    samples = samples.astype(np.float64)
    reference = EllipsoidCalibrator(field_strength=50.0).fit(samples).calibration_
    result = _run_online(programs["online"], samples, 50.0)
    assert result["samples"] == 100_000
    field = np.linalg.norm(samples - reference.hard_iron_offset, axis=1).mean()
    assert np.abs(np.array(result["hard_iron_offset"]) - reference.hard_iron_offset).max() <= 1e-3 * field
    matrix = np.array(result["soft_iron_matrix"])
    assert np.abs(matrix - reference.soft_iron_matrix).max() <= 1e-3 * np.abs(reference.soft_iron_matrix).max()


def test_online_calibrator_refuses_a_plane(programs):
    sensor = Magnetometer(hard_iron=[5.0, 5.0, 5.0], noise=0.1)
    from scipy.spatial.transform import Rotation

    yaw = Rotation.from_euler("z", np.linspace(0, 360, 500, endpoint=False)[:, None], degrees=True)
    samples = simulate_recording(sensor, attitude=yaw, seed=2).magnetometer
    text = "\n".join(" ".join(map(repr, row)) for row in samples.tolist())
    completed = subprocess.run([programs["online"]], input=text, capture_output=True, text=True)
    assert completed.returncode == 2
    assert completed.stderr.startswith("OnlineCalibration: error: the samples lie in a plane")


def test_heading_example_matches_python(programs):
    source = (C_DIR / "examples" / "Heading.c").read_text()
    numbers = lambda pattern: [float(v) for v in re.findall(r"-?\d+\.\d+", re.search(pattern, source).group(1))]  # noqa: E731
    offset = numbers(r"hardIronOffset = \{(.*?)\}")
    matrix = np.array(numbers(r"softIronMatrix = \{(.*?)\}\},")).reshape(3, 3)
    declination = numbers(r"declinationDegrees = (.*?);")[0]
    accelerometer = numbers(r"accelerometer = \{\.axis = \{(.*?)\}")
    raw = numbers(r"magnetometer = \{\.axis = \{(.*?)\}")
    calibrated = Calibration(np.float32(offset), np.float32(matrix)).apply(np.float32(raw))[0]
    magnetic = float(tilt_compensated(np.float32(accelerometer), calibrated))
    expected_true = float(true_heading(magnetic, np.float32(declination)))
    quaternion = triad(np.float32(accelerometer), calibrated)

    completed = subprocess.run([programs["heading"]], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stdout
    lines = completed.stdout.splitlines()
    c_calibrated = [float(v) for v in lines[0].split(":")[1].split()]
    c_magnetic, c_true = (float(v) for v in re.findall(r"(-?\d+\.\d+) deg", lines[1]))
    c_quaternion = [float(v) for v in lines[2].split(":")[1].split()]
    # The example prints 2 decimals (headings, field) and 4 (quaternion): half a unit of the last digit.
    assert np.allclose(c_calibrated, calibrated, atol=0.005 + 1e-5 * np.abs(calibrated).max())
    assert abs(c_magnetic - magnetic) <= 0.005 + 1e-3
    assert abs(c_true - expected_true) <= 0.005 + 1e-3
    assert np.allclose(c_quaternion, quaternion, atol=5e-5 + 2e-5)
