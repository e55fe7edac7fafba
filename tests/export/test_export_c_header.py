"""``rumbo export --format c-header``: a compiled program including the header computes
what :meth:`Calibration.apply` computes, through the Rumbo C library and through Fusion."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import InputError
from rumbo.export import EXPORTERS
from rumbo.export.c_header import format_c_header
from rumbo.fit import EllipsoidCalibrator
from rumbo.model import Calibration
from rumbo.sim import Magnetometer, simulate_recording

from support.c_support import build

# float32 rounding of b, K and the raw sample, and of the 9 products: a few 1e-7 of the
# inputs' size; the bound is the issue's apply tolerance.
RELATIVE_TOLERANCE = 1e-5

# The declarations of x-io's Fusion (FusionMath.h, FusionCalibration.h) that the header's
# Fusion block uses: the same unions and the same model, softIronMatrix * (raw - hardIronOffset).
FUSION_STUB = """
#ifndef FUSION_H
#define FUSION_H
typedef union { float array[3]; struct { float x; float y; float z; } axis; } FusionVector;
typedef union { float array[3][3];
    struct { float xx; float xy; float xz; float yx; float yy; float yz; float zx; float zy; float zz; } element; } FusionMatrix;
static inline FusionVector FusionCalibrationMagnetic(const FusionVector uncalibrated, const FusionMatrix softIronMatrix,
                                                     const FusionVector hardIronOffset) {
    const float x = uncalibrated.axis.x - hardIronOffset.axis.x;
    const float y = uncalibrated.axis.y - hardIronOffset.axis.y;
    const float z = uncalibrated.axis.z - hardIronOffset.axis.z;
    const FusionVector result = {.axis = {
        .x = softIronMatrix.element.xx * x + softIronMatrix.element.xy * y + softIronMatrix.element.xz * z,
        .y = softIronMatrix.element.yx * x + softIronMatrix.element.yy * y + softIronMatrix.element.yz * z,
        .z = softIronMatrix.element.zx * x + softIronMatrix.element.zy * y + softIronMatrix.element.zz * z}};
    return result;
}
#endif
"""


def _program(samples: np.ndarray, *, fusion: bool) -> str:
    rows = ",\n".join("    {" + ", ".join(f"{v!r}f" for v in row) + "}" for row in samples.tolist())
    if fusion:
        includes = '#define RUMBO_EXPORT_FUSION_ONLY\n#include "Fusion.h"\n#include "calibration.h"\n'
        body = """
        const FusionVector raw = {.axis = {.x = samples[i][0], .y = samples[i][1], .z = samples[i][2]}};
        const FusionVector out = FusionCalibrationMagnetic(raw, rumboCalibrationFusionSoftIronMatrix, rumboCalibrationFusionHardIronOffset);
        printf("%.9g %.9g %.9g\\n", (double) out.axis.x, (double) out.axis.y, (double) out.axis.z);"""
    else:
        includes = '#include "Rumbo.h"\n#include "calibration.h"\n'
        body = """
        const RumboVector raw = {.axis = {.x = samples[i][0], .y = samples[i][1], .z = samples[i][2]}};
        RumboVector out;
        if (RumboCalibrationApply(&rumboCalibration, raw, &out) != RumboResultOk) { return 1; }
        printf("%.9g %.9g %.9g\\n", (double) out.axis.x, (double) out.axis.y, (double) out.axis.z);"""
    return f"""#include <stdio.h>
{includes}
static const float samples[][3] = {{
{rows}
}};
int main(void) {{
    for (int i = 0; i < (int) (sizeof(samples) / sizeof(samples[0])); i++) {{{body}
    }}
    printf("field strength %.9g\\n", (double) RUMBO_CALIBRATION_FIELD_STRENGTH);
    return 0;
}}
"""


@pytest.fixture
def fitted():
    sensor = Magnetometer(
        hard_iron=[420.0, -310.0, 95.0],
        scale=[1.2, 0.85, 1.0],
        nonorthogonality_deg=[2.0, -1.0, 3.0],
        gain=8.0,
        noise=1.0,
    )
    recording = simulate_recording(sensor, n=800, seed=21)
    fit = EllipsoidCalibrator(field_strength=23.5, units="uT", matrix="cholesky").fit(recording.magnetometer)
    return fit.calibration_, recording.magnetometer[:25].astype(np.float32).astype(np.float64)


def _compile_and_run(tmp_path, header: str, samples: np.ndarray, *, fusion: bool) -> tuple[np.ndarray, float]:
    (tmp_path / "calibration.h").write_text(header)
    (tmp_path / "Fusion.h").write_text(FUSION_STUB)
    (tmp_path / "program.c").write_text(_program(samples, fusion=fusion))
    program = build([tmp_path / "program.c"], tmp_path / "program", include=[tmp_path])
    completed = subprocess.run([program], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stdout
    lines = completed.stdout.splitlines()
    return np.array([[float(v) for v in line.split()] for line in lines[:-1]]), float(lines[-1].split()[-1])


@pytest.mark.parametrize("fusion", [False, True], ids=["rumbo", "fusion"])
def test_compiled_header_computes_calibration_apply(tmp_path, fitted, fusion):
    calibration, samples = fitted
    assert abs(calibration.rotation_deg) > 0.1  # a non-symmetric K: a transposed matrix would show
    output, field_strength = _compile_and_run(tmp_path, format_c_header(calibration), samples, fusion=fusion)
    expected = calibration.apply(samples)
    assert np.all(np.abs(output - expected) <= RELATIVE_TOLERANCE * np.linalg.norm(expected, axis=1, keepdims=True))
    assert field_strength == pytest.approx(23.5, rel=1e-7)


def test_registered_and_written_by_the_cli(tmp_path, fitted, capsys):
    calibration, _ = fitted
    assert EXPORTERS["c-header"] is format_c_header
    path = tmp_path / "cal.json"
    calibration.save(path)
    output = tmp_path / "calibration.h"
    assert main(["export", str(path), "--format", "c-header", "-o", str(output)]) == 0
    assert output.read_text() == format_c_header(calibration)
    text = output.read_text()
    assert "raw in counts, output in uT" in text and '#include "RumboCalibration.h"' in text


def test_custom_name_gives_distinct_symbols(tmp_path):
    first = format_c_header(Calibration([1.0, 2.0, 3.0], np.eye(3)), name="compassOne")
    second = format_c_header(Calibration([0.0, 0.0, 0.0], 2 * np.eye(3)), name="compassTwo")
    (tmp_path / "one.h").write_text(first)
    (tmp_path / "two.h").write_text(second)
    (tmp_path / "program.c").write_text(
        '#include <stdio.h>\n#include "Rumbo.h"\n#include "one.h"\n#include "two.h"\n'
        "int main(void) {\n    const RumboVector raw = {.axis = {.x = 2.0f, .y = 2.0f, .z = 2.0f}};\n"
        "    RumboVector a, b;\n    RumboCalibrationApply(&compassOne, raw, &a);\n    RumboCalibrationApply(&compassTwo, raw, &b);\n"
        '    printf("%g %g %g %g\\n", (double) a.axis.x, (double) a.axis.z, (double) b.axis.x, (double) COMPASS_TWO_FIELD_STRENGTH);\n'
        "    return 0;\n}\n"
    )
    program = build([tmp_path / "program.c"], tmp_path / "program", include=[tmp_path])
    assert subprocess.run([program], capture_output=True, text=True).stdout.split() == ["1", "-1", "4", "1"]


@pytest.mark.parametrize("name", ["", "1abc", "rumbo_calibration", "a b"])
def test_name_must_be_a_plain_identifier(name):
    with pytest.raises(InputError, match="name must be a C identifier"):
        format_c_header(Calibration([0.0, 0.0, 0.0], np.eye(3)), name=name)


def test_value_beyond_float_range_is_refused():
    with pytest.raises(InputError, match="does not fit in a C float"):
        format_c_header(Calibration([1e39, 0.0, 0.0], np.eye(3)))


def test_cli_error_is_one_line(tmp_path, capsys):
    path = tmp_path / "cal.json"
    Calibration([1e39, 0.0, 0.0], np.eye(3)).save(path)
    assert main(["export", str(path), "--format", "c-header"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("rumbo: error: ") and error.count("\n") == 1


INERTIAL_STUB = FUSION_STUB.replace(
    "#endif\n",
    """static inline FusionVector FusionCalibrationInertial(const FusionVector uncalibrated, const FusionMatrix misalignment,
                                                     const FusionVector sensitivity, const FusionVector offset) {
    const FusionVector scaled = {.axis = {.x = (uncalibrated.axis.x - offset.axis.x) * sensitivity.axis.x,
        .y = (uncalibrated.axis.y - offset.axis.y) * sensitivity.axis.y,
        .z = (uncalibrated.axis.z - offset.axis.z) * sensitivity.axis.z}};
    return FusionCalibrationMagnetic(scaled, misalignment, (FusionVector) {.axis = {0.0f, 0.0f, 0.0f}});
}
#endif
""",
    1,
)


def test_an_accelerometer_header_beside_a_magnetometer_header(tmp_path, capsys):
    """Issue 14, item 8: accelerometer names, and both headers (default names) in one program."""
    magnetometer = Calibration([10.0, -4.0, 2.0], np.diag([0.5, 0.25, 0.5]), units="uT")
    accelerometer = Calibration(
        [12.0, -30.0, 8.0],
        [[0.004, 0.0001, 0.0], [0.0, 0.0039, 0.0], [0.0, 0.0, 0.0041]],
        units="g",
        sensor="accelerometer",
    )
    header = format_c_header(accelerometer)
    assert (
        "Accelerometer calibration" in header
        and "hard iron" not in header.lower()
        and "soft iron" not in header.lower()
    )
    assert (
        "RUMBO_ACCELEROMETER_CALIBRATION_OFFSET" in header
        and "#ifndef RUMBO_ACCELEROMETER_CALIBRATION_EXPORTED_H" in header
    )
    (tmp_path / "mag.h").write_text(format_c_header(magnetometer))
    (tmp_path / "acc.h").write_text(header)
    (tmp_path / "Fusion.h").write_text(INERTIAL_STUB)
    (tmp_path / "program.c").write_text(
        '#include <stdio.h>\n#include "Fusion.h"\n#include "Rumbo.h"\n#include "mag.h"\n#include "acc.h"\n'
        "int main(void) {\n    const RumboVector raw = {.axis = {.x = 262.0f, .y = -20.0f, .z = 252.0f}};\n"
        "    RumboVector m, a;\n    RumboCalibrationApply(&rumboCalibration, raw, &m);\n"
        "    RumboCalibrationApply(&rumboAccelerometerCalibration, raw, &a);\n"
        "    const FusionVector f = FusionCalibrationInertial((FusionVector) {.axis = {262.0f, -20.0f, 252.0f}},\n"
        "        rumboAccelerometerCalibrationFusionMisalignment, rumboAccelerometerCalibrationFusionSensitivity,\n"
        "        rumboAccelerometerCalibrationFusionOffset);\n"
        '    printf("%.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\\n", (double) m.axis.x, (double) m.axis.y, (double) m.axis.z,\n'
        "        (double) a.axis.x, (double) a.axis.y, (double) a.axis.z, (double) f.axis.x, (double) f.axis.y, (double) f.axis.z);\n"
        "    return 0;\n}\n"
    )
    program = build([tmp_path / "program.c"], tmp_path / "program", include=[tmp_path])
    values = np.array(subprocess.run([program], capture_output=True, text=True, check=True).stdout.split(), dtype=float)
    raw = np.array([[262.0, -20.0, 252.0]])
    np.testing.assert_allclose(values[0:3], magnetometer.apply(raw)[0], rtol=RELATIVE_TOLERANCE)
    np.testing.assert_allclose(values[3:6], accelerometer.apply(raw)[0], rtol=RELATIVE_TOLERANCE)
    np.testing.assert_allclose(values[6:9], accelerometer.apply(raw)[0], rtol=RELATIVE_TOLERANCE)  # Fusion's formula
    path = tmp_path / "acc.json"
    accelerometer.save(path)
    assert main(["export", str(path), "--format", "c-header", "--name", "imuAccel", "-o", str(tmp_path / "a.h")]) == 0
    assert "#define IMU_ACCEL_EXPORTED_H" in (tmp_path / "a.h").read_text()
    assert main(["export", str(path), "--format", "ardupilot"]) == 2
    assert "export it as json, c-header, matlab or uquad" in capsys.readouterr().err
    assert main(["export", str(path), "--format", "uquad", "--name", "x"]) == 2
    assert "--name applies to the c-header format, not uquad" in capsys.readouterr().err
