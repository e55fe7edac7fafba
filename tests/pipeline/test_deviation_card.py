"""``rumbo fit LOG --method deviation`` (issue 16, item 3): a 2-D compass's deviation card from a
rover's log against its attitude yaw, its GPS course and known headings; the heeling error of a
tilted hull removed; a vehicle that tilts too much, and a swing with a gap, refused; the card
printed, written and exported."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.fit.deviation import fit_deviation
from rumbo.io import SensorLog, read_log, write_delimited
from rumbo.orientation.heading import level_heading
from rumbo.pipeline import EarthField, Settings, deviation_card
from rumbo.pipeline.level_compass import heeling_error_deg, tilt_limit_deg
from rumbo.sim import Magnetometer, simulate_recording

pytest.importorskip("pyulog")
from support.ulog_writer import INFO, flight_topics, write_ulog  # noqa: E402
from support.vehicle_flight import FIELD_GAUSS, ROVER_SENSOR, simulate_rover, true_deviation_deg  # noqa: E402

HEADINGS = np.arange(0.0, 360.0, 1.0)
FIELD_UT = EarthField(FIELD_GAUSS * 100.0)


@pytest.fixture(scope="module")
def rover_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("rover") / "rover.ulg"
    write_ulog(path, flight_topics(simulate_rover().flight), info=INFO)
    return path


@pytest.fixture(scope="module")
def rover(rover_log):
    return read_log(rover_log)


def card_error(result) -> np.ndarray:
    return result.card.deviation_deg(HEADINGS) - true_deviation_deg(HEADINGS)


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def test_against_the_logged_attitude(rover):
    # The rover's attitude is the truth and its compass has 1 mG of noise on 177 mG (0.3°) at
    # 6000 samples: what remains is the heeling correction's first-order residue (the sensor's
    # own soft iron scales the vertical field it leaks), hundredths of a degree.
    result = deviation_card(rover, Settings(method="deviation"))
    assert result.reference.startswith("the log's attitude yaw (PX4 vehicle_attitude), 6000 samples")
    assert np.abs(true_deviation_deg(HEADINGS)).max() > 20.0  # a card of tens of degrees
    assert rms(card_error(result)) < 0.05
    assert result.earth_field.geomagnetic.model == "WMM-2010"
    assert result.declination_deg == pytest.approx(np.degrees(np.arctan2(FIELD_GAUSS[1], FIELD_GAUSS[0])), abs=0.01)
    assert any("vehicle's own yaw estimate" in note for note in result.notes)
    # ±2° of roll and pitch at Montevideo's dip: over the 1° limit (1.2° of tilt), so a warning.
    tilt = result.tilt
    assert (
        tilt["limit_deg"] == pytest.approx(tilt_limit_deg(-39.89), abs=0.01)
        and tilt["known_from"] == "the log's attitude"
    )
    assert 1.0 < tilt["heeling_error_rms_deg"] < 2.0 and any("tilts 2.0 deg RMS" in w for w in result.warnings)


def test_against_the_gps_course(rover):
    # The course comes from positions 2 s apart with a 1 m GPS wander correlated over 30 s:
    # 0.36 m of it in 2 s at 3 m/s is 3.4° of course noise per sample, averaged by the fit.
    result = deviation_card(rover, Settings(method="deviation", heading_reference="course"))
    assert result.reference.startswith("GPS course over ground at 1.5 m/s or faster")
    assert 2.5 < result.fit.residual_rms_deg < 4.5
    error = card_error(result)
    assert rms(error) < 1.5
    # The jackknife's standard deviation covers the card's error at every one of its headings.
    table = result.card.deviation_deg(np.arange(0.0, 360.0, 15.0)) - true_deviation_deg(np.arange(0.0, 360.0, 15.0))
    assert np.all(np.abs(table) < 3 * result.fit.card_std_deg)
    # Too fast a threshold leaves nothing.
    with pytest.raises(Exception, match="no sample has a reference heading"):
        deviation_card(rover, Settings(method="deviation", heading_reference="course", min_speed=10.0))


def swing(yaw_deg, *, roll_deg=None, sensor: Magnetometer = ROVER_SENSOR, seed: int = 0):
    """A level (or heeled) compass at the given true headings, with its accelerometer."""
    yaw = np.asarray(yaw_deg, dtype=float)
    roll = np.zeros_like(yaw) if roll_deg is None else np.asarray(roll_deg, dtype=float)
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, np.zeros_like(yaw), roll]), degrees=True)
    from rumbo.sim import Accelerometer

    recording = simulate_recording(sensor, attitude=attitude, field_ned=FIELD_GAUSS, accelerometer=Accelerometer(),
                                   seed=seed)  # fmt: skip
    return recording, attitude


def test_a_classic_swing_at_known_headings(tmp_path, capsys):
    # Eight headings 45° apart, 20 samples each, in a CSV with yaw_deg only (no tilt known).
    yaw = np.repeat(np.arange(0.0, 360.0, 45.0), 20)
    recording, _ = swing(yaw)
    path = tmp_path / "swing.csv"
    columns = {"t": np.arange(yaw.size) * 0.1, **{f"m{a}": recording.magnetometer[:, i] for i, a in enumerate("xyz")}}
    write_delimited(path, {**columns, "yaw_deg": yaw})
    card = tmp_path / "card.json"
    site = ["--location", "-34.90,-56.16", "--date", "2012-07-01"]
    assert main(["fit", str(path), "--method", "deviation", *site, "-o", str(card)]) == 0
    captured = capsys.readouterr()
    assert "tilt is unknown" in captured.err and "compass  deviation  magnetic" in captured.out
    document = json.loads(card.read_text())
    assert document["kind"] == "deviation_card" and len(document["card"]) == 24
    # 45° apart in true heading; in compass heading up to 66° apart, the deviation changing by 21°
    # between two of them: a warning, not a refusal.
    assert 45.0 < document["fit"]["largest_heading_gap_deg"] < 70.0
    assert any("without a sample" in warning for warning in document["warnings"])
    rows = {row["compass_heading_deg"]: row["deviation_deg"] for row in document["card"]}
    truth = true_deviation_deg(np.array(list(rows)))
    # Eight headings determine the five coefficients of a level compass: 1 mG of noise on a
    # horizontal reading of about 0.15 G is 0.38° a sample, 0.085° over a heading's 20, and the
    # card between eight such headings errs by about √(5/8) of that; 4 standard deviations.
    np.testing.assert_allclose(list(rows.values()), truth, atol=4 * 0.085 * np.sqrt(5 / 8))
    # The exports: CSV and the text table, from the file.
    assert main(["export", str(card), "--format", "csv"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "compass_heading_deg,deviation_deg,magnetic_heading_deg,std_deg" and len(lines) == 25
    assert main(["export", str(card), "--format", "text"]) == 0
    text = capsys.readouterr().out
    assert "true heading      magnetic heading + declination (-9.83 deg)" in text
    assert main(["export", str(card), "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out) == document
    assert main(["export", str(card), "--format", "ardupilot"]) == 2
    assert "exports to text, csv, json" in capsys.readouterr().err


def test_the_heeling_error_is_removed_from_the_card():
    # A sailing boat heels 6° to leeward, the wind from the north-east: its heel changes with its
    # heading, and a level compass's heeling error with it (tan 40° · sin 6° ≈ 5° at most). The card
    # fitted to the raw deviations carries that error; removed, the card is the level compass's.
    yaw = np.arange(0.0, 360.0, 0.5)
    roll = 6.0 * np.sin(np.radians(yaw - 45.0))
    recording, attitude = swing(yaw, roll_deg=roll)
    log = SensorLog(recording.magnetometer, accelerometer=recording.accelerometer, accelerometer_units="g",
                    time=np.arange(yaw.size) * 0.1, extra={"yaw_deg": yaw})  # fmt: skip
    result = deviation_card(log, Settings(method="deviation", earth_field=FIELD_UT))
    assert result.tilt["known_from"] == "the accelerometer"
    corrected = rms(card_error(result))
    compass = level_heading(recording.magnetometer)
    declination = np.degrees(np.arctan2(FIELD_GAUSS[1], FIELD_GAUSS[0]))
    raw = fit_deviation(compass, (yaw - declination - compass + 180.0) % 360.0 - 180.0)
    uncorrected = rms(raw.card.deviation_deg(HEADINGS) - true_deviation_deg(HEADINGS))
    assert uncorrected > 1.0 and corrected < uncorrected / 10
    # The correction is the heeling error of a perfect compass, in closed form for a pure roll φ at
    # heading north: atan(tan|I| sin φ), toward the low side.
    one = Rotation.from_euler("ZYX", [[0.0, 0.0, 6.0]], degrees=True)
    inclination = np.degrees(np.arctan2(FIELD_GAUSS[2], np.hypot(*FIELD_GAUSS[:2])))
    expected = np.degrees(np.arctan(np.tan(np.radians(abs(inclination))) * np.sin(np.radians(6.0))))
    north_up = Rotation.from_euler("z", [np.degrees(np.arctan2(FIELD_GAUSS[1], FIELD_GAUSS[0]))], degrees=True)
    assert abs(heeling_error_deg(north_up * one, FIELD_GAUSS)[0]) == pytest.approx(expected, abs=1e-9)
    assert any("tilts" in warning for warning in result.warnings)


def test_a_vehicle_that_tilts_too_much_is_refused(tmp_path, capsys):
    # A multicopter tilting within ±30°: a level compass errs by many degrees from tilt alone.
    yaw = np.arange(0.0, 360.0, 0.5)
    recording, _ = swing(yaw, roll_deg=25.0 * np.sin(np.radians(7 * yaw)))
    path = tmp_path / "tilting.csv"
    columns = {f"m{a}": recording.magnetometer[:, i] for i, a in enumerate("xyz")}
    columns.update({f"a{a}": recording.accelerometer[:, i] for i, a in enumerate("xyz")})
    write_delimited(path, {"t": np.arange(yaw.size) * 0.1, **columns, "yaw_deg": yaw})
    field = ",".join(f"{v:.4f}" for v in FIELD_UT.ned)
    assert main(["fit", str(path), "--method", "deviation", "--field", field]) == 2
    error = capsys.readouterr().err.splitlines()[-1]
    assert error.startswith("rumbo: error: a 2-D deviation card cannot serve this vehicle")
    assert "--method orientations" in error


def test_a_swing_with_a_gap_is_refused():
    yaw = np.arange(0.0, 200.0, 0.5)
    recording, _ = swing(yaw)
    log = SensorLog(recording.magnetometer, time=np.arange(yaw.size) * 0.1, extra={"yaw_deg": yaw})
    with pytest.raises(Exception, match="without a sample .more than 90.: the card would be a guess"):
        deviation_card(log, Settings(method="deviation", earth_field=FIELD_UT))


def test_cli_on_the_rover_log(rover_log, tmp_path, capsys):
    card = tmp_path / "card.json"
    assert main(["fit", str(rover_log), "--method", "deviation", "--heading-reference", "course", "-o", str(card)]) == 0
    out = capsys.readouterr().out
    assert "reference         GPS course over ground" in out and "tilt limit        1.2 deg" in out
    assert f"written           {card}" in out
    document = json.loads(card.read_text())
    assert document["reference_field"]["model"] == "WMM-2010" and document["tilt"]["known_from"] == "the log's attitude"
    assert all(row["std_deg"] > 0 for row in document["card"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--heading-reference", "poses"], "--heading-reference poses needs a yaw_deg column"),
        (["--heading-offset"], "A is the offset"),
        (["--align", "gravity"], "corrects headings; drop --align"),
        (["--robust"], "--method deviation takes none"),
        (["--min-speed", "0"], "--min-speed must be a positive speed"),
    ],
)
def test_option_errors(rover_log, argv, message, capsys):
    assert main(["fit", str(rover_log), "--method", "deviation", *argv]) == 2
    assert message in capsys.readouterr().err.splitlines()[-1]


def test_a_log_without_a_reference_or_a_field(tmp_path, capsys):
    path = tmp_path / "bare.csv"
    write_delimited(path, {"mx": np.cos(np.arange(50.0)), "my": np.sin(np.arange(50.0)), "mz": np.zeros(50)})
    assert main(["fit", str(path), "--method", "deviation"]) == 2
    assert "needs the Earth's field and" in capsys.readouterr().err
    assert main(["fit", str(path), "--method", "deviation", "--field", "17,-3,-15"]) == 2
    assert "has no reference heading" in capsys.readouterr().err
    assert (
        main(["fit", str(path), "--method", "deviation", "--field", "17,-3,-15", "--heading-reference", "course"]) == 2
    )
    assert "needs GPS positions with times" in capsys.readouterr().err
    assert main(["fit", str(path), "--heading-reference", "course"]) == 2
    assert "applies to --method deviation only" in capsys.readouterr().err
