"""Firmware in the loop: does the board's own calibration agree with rumbo's on what it printed?

Run by ``c/firmware/firmware.py`` with the Python that has rumbo installed (the repository's
``.venv``): reads the UART text the in-the-loop sketch (``c/firmware/loop/RumboInTheLoop.ino``)
printed in simavr, as ``rumbo record`` would have saved it, with rumbo's mongoose reader;
runs ``rumbo fit`` on it (ellipsoid, ALS, symmetric K, field strength 1, what the board's
``RumboOnlineCalibratorSolve(..., 1.0f, ...)`` computes); compares the board's last
``#RUMBO CALIBRATION`` line with it to the online vectors' tolerance (vectors/online.json);
prints one JSON object.

With RECORDED.csv (what ``rumbo record --port`` saved from the simulated board's
pseudo-terminal) it fits that too and compares it with the board the same way.

Usage: loop_check.py BOARD_OUTPUT.txt WORK_DIRECTORY [RECORDED.csv]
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


def rumbo_fit(log: pathlib.Path, output: pathlib.Path, format_options: list[str]) -> tuple[dict | None, str]:
    """rumbo fit as a user would run it on the board's lines: the fit the board computes."""
    completed = subprocess.run(
        [
            str(pathlib.Path(sys.executable).parent / "rumbo"),
            "fit",
            str(log),
            *format_options,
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
            str(output),
        ],
        capture_output=True,
        text=True,
    )
    if completed.returncode != 0:
        return None, (completed.stderr or completed.stdout)[-500:]
    return json.loads(output.read_text(encoding="utf-8")), "ok"


def agreement(board: list[str], fitted: dict, samples: np.ndarray) -> dict:
    """The board's calibration line against a rumbo fit, as fractions of the online vectors' tolerance."""
    offset = np.array(fitted["hard_iron_offset"], dtype=float)
    matrix = np.array(fitted["soft_iron_matrix"], dtype=float)
    board_offset = np.array([_float(word) for word in board[3:6]])
    board_matrix = np.array([_float(word) for word in board[6:15]]).reshape(3, 3)
    tolerance = json.loads((ROOT / "vectors" / "online.json").read_text(encoding="utf-8"))["tolerance"]
    # the field in raw units (mean |raw - b|), as the vectors' field_magnitude
    magnitude = float(np.mean(np.linalg.norm(samples - offset, axis=1)))
    offset_error = float(np.max(np.abs(board_offset - offset)) / (tolerance["offset_relative_to_field"] * magnitude))
    matrix_error = float(
        np.max(np.abs(board_matrix - matrix)) / (tolerance["matrix_relative"] * np.max(np.abs(matrix)))
    )
    return {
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
        "agrees": offset_error <= 1.0 and matrix_error <= 1.0,
    }


def main(argv: list[str]) -> int:
    text_path, work = pathlib.Path(argv[0]), pathlib.Path(argv[1])
    text = text_path.read_text(encoding="ascii", errors="replace")
    boards = [line.split() for line in text.splitlines() if line.startswith("#RUMBO CALIBRATION ")]
    loop = next((line.split() for line in text.splitlines() if line.startswith("#RUMBO LOOP ")), None)
    sample_lines = sum(line.startswith("!") for line in text.splitlines())
    log = read_mongoose(text_path)  # what rumbo fit --format mongoose reads
    fitted, status = rumbo_fit(text_path, work / "rumbo-fit.json", ["--format", "mongoose"])
    result = {
        "lines_printed": sample_lines,
        "lines_read": int(len(log.magnetometer)),
        "other_lines": len(text.splitlines()) - sample_lines,
        "board_solves": len(boards),
        "rumbo_fit": status,
    }
    if loop:
        result["board"] = dict(zip(loop[2::2], (int(value) for value in loop[3::2])))
    if fitted is None or not boards:
        result["passed"] = False
        print(json.dumps(result))
        return 0
    board_samples = int(boards[-1][2])
    compared = agreement(boards[-1], fitted, np.asarray(log.magnetometer, dtype=float))
    agrees = compared.pop("agrees")
    result.update({"board_samples": board_samples, **compared})
    result["passed"] = bool(board_samples == result["lines_read"] == sample_lines and agrees)
    if len(argv) > 2:  # what rumbo record saved from the board's pseudo-terminal
        recorded_path = pathlib.Path(argv[2])
        rows = recorded_path.read_text(encoding="utf-8").splitlines()
        header = rows[0].split(",")
        columns = [header.index(name) for name in ("mx", "my", "mz")]
        samples = np.array([[float(row.split(",")[index]) for index in columns] for row in rows[1:]])
        recorded_fit, recorded_status = rumbo_fit(recorded_path, work / "rumbo-fit-recorded.json", [])
        recorded = {"file": recorded_path.name, "samples": len(samples), "rumbo_fit": recorded_status}
        if recorded_fit is not None:
            compared = agreement(boards[-1], recorded_fit, samples)
            recorded["agreement"] = compared["agreement"]
            recorded["passed"] = bool(compared["agrees"] and len(samples) == board_samples)
        else:
            recorded["passed"] = False
        result["rumbo_record"] = recorded
        result["passed"] = result["passed"] and recorded["passed"]
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
