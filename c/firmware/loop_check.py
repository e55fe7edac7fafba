"""Firmware in the loop: does the board's own calibration agree with rumbo's on what it printed?

Run by ``c/firmware/firmware.py`` with the Python that has rumbo installed (the repository's
``.venv``): reads the UART text the in-the-loop sketch (``c/firmware/loop/RumboInTheLoop.ino``)
printed in simavr, as ``rumbo record`` would have saved it, with rumbo's mongoose reader;
runs ``rumbo fit`` on it (ellipsoid, ALS, symmetric K, field strength 1, what the board's
``RumboOnlineCalibratorSolve(..., 1.0f, ...)`` computes); compares the board's last
``#RUMBO CALIBRATION`` line with it to the online vectors' tolerance (vectors/online.json);
prints one JSON object.

Usage: loop_check.py BOARD_OUTPUT.txt WORK_DIRECTORY
"""

from __future__ import annotations

import json
import pathlib
import struct
import subprocess
import sys

import numpy as np

from rumbo.io.formats.mongoose import read_mongoose

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _float(word: str) -> float:
    return struct.unpack("<f", struct.pack("<I", int(word, 16)))[0]


def main(argv: list[str]) -> int:
    text_path, work = pathlib.Path(argv[0]), pathlib.Path(argv[1])
    text = text_path.read_text(encoding="ascii", errors="replace")
    boards = [line.split() for line in text.splitlines() if line.startswith("#RUMBO CALIBRATION ")]
    loop = next((line.split() for line in text.splitlines() if line.startswith("#RUMBO LOOP ")), None)
    sample_lines = sum(line.startswith("!") for line in text.splitlines())
    log = read_mongoose(text_path)  # what rumbo record / rumbo fit --format mongoose read
    cal_path = work / "rumbo-fit.json"
    completed = subprocess.run(
        [
            str(pathlib.Path(sys.executable).parent / "rumbo"),
            "fit",
            str(text_path),
            "--format",
            "mongoose",
            "--method",
            "ellipsoid",
            "--estimator",
            "als",
            "--matrix",
            "symmetric",
            "--field-strength",
            "1",
            "--force",
            "-q",
            "-o",
            str(cal_path),
        ],
        capture_output=True,
        text=True,
    )
    result = {
        "lines_printed": sample_lines,
        "lines_read": int(len(log.magnetometer)),
        "other_lines": len(text.splitlines()) - sample_lines,
        "board_solves": len(boards),
        "rumbo_fit": "ok" if completed.returncode == 0 else (completed.stderr or completed.stdout)[-500:],
    }
    if loop:
        numbers = dict(zip(loop[2::2], (int(value) for value in loop[3::2])))
        result["board"] = numbers
    if completed.returncode != 0 or not boards:
        result["passed"] = False
        print(json.dumps(result))
        return 0
    fitted = json.loads(cal_path.read_text(encoding="utf-8"))
    offset = np.array(fitted["hard_iron_offset"], dtype=float)
    matrix = np.array(fitted["soft_iron_matrix"], dtype=float)
    last = boards[-1]
    board_samples = int(last[2])
    board_offset = np.array([_float(word) for word in last[3:6]])
    board_matrix = np.array([_float(word) for word in last[6:15]]).reshape(3, 3)
    tolerance = json.loads((ROOT / "vectors" / "online.json").read_text(encoding="utf-8"))["tolerance"]
    samples = np.asarray(log.magnetometer, dtype=float)
    # the field in raw units (mean |raw - b|), as the vectors' field_magnitude
    magnitude = float(np.mean(np.linalg.norm(samples - offset, axis=1)))
    offset_error = float(np.max(np.abs(board_offset - offset)) / (tolerance["offset_relative_to_field"] * magnitude))
    matrix_error = float(
        np.max(np.abs(board_matrix - matrix)) / (tolerance["matrix_relative"] * np.max(np.abs(matrix)))
    )
    result.update(
        {
            "board_samples": board_samples,
            "board_hard_iron_offset": board_offset.tolist(),
            "rumbo_fit_hard_iron_offset": offset.tolist(),
            "board_soft_iron_matrix": board_matrix.tolist(),
            "rumbo_fit_soft_iron_matrix": matrix.tolist(),
            "agreement": {
                "offset_error_over_tolerance": round(offset_error, 4),
                "matrix_error_over_tolerance": round(matrix_error, 4),
                "tolerance": "vectors/online.json: offset "
                f"{tolerance['offset_relative_to_field']} of the field, K {tolerance['matrix_relative']} of its largest entry",
            },
        }
    )
    result["passed"] = bool(
        board_samples == result["lines_read"] == sample_lines and offset_error <= 1.0 and matrix_error <= 1.0
    )
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
