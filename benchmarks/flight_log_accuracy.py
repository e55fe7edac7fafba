"""Accuracy of calibrating from a vehicle's own log (issue 16): the numbers of docs/flight-logs.md.

1. ``--method orientations`` on the simulated flight of ``tests/support/vehicle_flight.py`` (tilting
   within ±30° at Montevideo on 2012-07-01; logged attitude with 0.5° of noise per axis, a 2°
   yaw bias and a 20 ms lag), written as an ArduPilot text log, a PX4 ULog and a ROS 2 bag by
   the test writers: tilt-compensated heading RMS on 2000 static poses in the envelope, with
   and without ``--heading-offset``, the offset, the residual angle and the lag estimate.
2. ``--method deviation`` on the simulated rover (±2° of roll and pitch, 3 m/s, GPS wandering
   1 m over 30 s): the card's error against the level compass's true deviation, against the
   logged attitude and the GPS course; a heeling sailing boat with and without levelling.
3. BROAD trials (``../shared/data/broad``; the script fails without them) with ``opt_quat`` as the
   logged attitude: world-frame heading spread raw and calibrated, the offset and the lag.

Run: ``.venv/bin/python benchmarks/flight_log_accuracy.py`` (about a minute; ``--check``: one BROAD
trial; ``--write``: into BENCHMARKS.md).
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))
import _harness  # noqa: E402

from rumbo.assess.world_field import world_field  # noqa: E402
from rumbo.earth.geomag import field as geomagnetic_field  # noqa: E402
from rumbo.fit.deviation import fit_deviation  # noqa: E402
from rumbo.fit.known_orientations import OrientationCalibrator  # noqa: E402
from rumbo.io import SensorLog, read_log  # noqa: E402
from rumbo.orientation.heading import level_heading  # noqa: E402
from rumbo.pipeline import EarthField, Settings, calibrate, deviation_card  # noqa: E402
from rumbo.sim import Accelerometer, simulate_recording  # noqa: E402

from support.dataflash_writer import flight_messages, write_text  # noqa: E402
from support.ros2_writer import write_flight_bag  # noqa: E402
from support.ulog_writer import INFO, flight_topics, write_ulog  # noqa: E402
from support.vehicle_flight import (  # noqa: E402
    FIELD_GAUSS,
    GPS_MINUS_UTC,
    ROVER_SENSOR,
    accelerating_log,
    glitch_topics,
    heading_error_deg,
    simulate_rover,
    simulate_vehicle_flight,
    true_deviation_deg,
)

HEADINGS = np.arange(0.0, 360.0, 1.0)


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def orientations(folder: Path) -> None:
    flight = simulate_vehicle_flight(60.0, yaw_bias_deg=2.0, lag_s=0.02).flight
    paths = {
        "ArduPilot text log": folder / "flight.log",
        "PX4 ULog": folder / "flight.ulg",
        "ROS 2 bag": folder / "bag",
    }
    write_text(paths["ArduPilot text log"], flight_messages(flight, gps_minus_utc=GPS_MINUS_UTC))
    write_ulog(paths["PX4 ULog"], flight_topics(flight), info=INFO)
    write_flight_bag(paths["ROS 2 bag"], flight)
    scale = {"mgauss": 1000.0, "gauss": 1.0, "uT": 100.0}
    print("| log | heading RMS, --heading-offset | without | offset | residual angle RMS | lag estimate |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, path in paths.items():
        log = read_log(path)
        raw_scale = scale[log.magnetometer_units]
        with_offset = calibrate(log, Settings(method="orientations", heading_offset=True))
        without = calibrate(log, Settings(method="orientations"))
        attitude = with_offset.orientations["attitude"]
        print(
            f"| {name} | {rms(heading_error_deg(with_offset.calibration, raw_scale=raw_scale)):.3f}° "
            f"| {rms(heading_error_deg(without.calibration, raw_scale=raw_scale)):.2f}° "
            f"| {with_offset.orientations['heading_offset_deg']:+.2f} ± "
            f"{with_offset.orientations['heading_offset_std_deg']:.2f}° "
            f"| {attitude['residual_angle_rms_deg']:.2f}° "
            f"| {1000 * attitude['lag_estimate_s']:+.1f} ± {1000 * attitude['lag_std_s']:.1f} ms |"
        )
    unbiased = folder / "unbiased.log"
    write_text(unbiased, flight_messages(simulate_vehicle_flight(60.0, lag_s=0.02, seed=12).flight,
                                         gps_minus_utc=GPS_MINUS_UTC))  # fmt: skip
    plain = calibrate(read_log(unbiased), Settings(method="orientations")).calibration
    print(
        f"\nno yaw bias, 20 ms lag, ArduPilot text log, no --heading-offset: heading RMS "
        f"{rms(heading_error_deg(plain, raw_scale=1000.0)):.3f}°"
    )
    glitch = folder / "glitch.ulg"
    write_ulog(glitch, glitch_topics(flight), info=INFO)
    log = read_log(glitch)
    flagged = calibrate(log, Settings(method="orientations", heading_offset=True))
    blind = calibrate(dataclasses.replace(log, extra={}), Settings(method="orientations", heading_offset=True))
    print(
        f"\nEKF yaw 10° off for 10 s, flagged in estimator_status: heading RMS "
        f"{rms(heading_error_deg(flagged.calibration)):.3f}° with the flags, {rms(heading_error_deg(blind.calibration)):.2f}° "
        f"without ({flagged.orientations['attitude']['weights']['left_out_unhealthy']} samples left out)"
    )
    log, logged, accelerating = accelerating_log()
    field = EarthField(FIELD_GAUSS * 100.0)
    weighted = calibrate(log, Settings(method="orientations", earth_field=field)).calibration
    plain = OrientationCalibrator(field_ned=field.ned).fit(log.magnetometer, logged).calibration_
    print(
        f"\naccelerating a third of the time (0.5 g, 3° taken for tilt): heading RMS {rms(heading_error_deg(weighted)):.3f}° "
        f"weighted, {rms(heading_error_deg(plain)):.2f}° without the weights"
    )


def deviation(folder: Path) -> None:
    path = folder / "rover.ulg"
    write_ulog(path, flight_topics(simulate_rover().flight), info=INFO)
    rover = read_log(path)
    truth = true_deviation_deg(HEADINGS)
    print(f"\nrover's true deviation: {truth.min():+.1f}° to {truth.max():+.1f}°")
    print("| reference | card error RMS | max | residual RMS | largest jackknife std |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for reference in ("attitude", "course"):
        result = deviation_card(rover, Settings(method="deviation", heading_reference=reference))
        error = result.card.deviation_deg(HEADINGS) - truth
        print(
            f"| {reference} | {rms(error):.3f}° | {np.abs(error).max():.3f}° | {result.fit.residual_rms_deg:.2f}° "
            f"| {result.fit.card_std_deg.max():.3f}° |"
        )
    yaw = np.arange(0.0, 360.0, 0.5)
    roll = 6.0 * np.sin(np.radians(yaw - 45.0))
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, np.zeros_like(yaw), roll]), degrees=True)
    recording = simulate_recording(
        ROVER_SENSOR, attitude=attitude, field_ned=FIELD_GAUSS, accelerometer=Accelerometer()
    )
    log = SensorLog(recording.magnetometer, accelerometer=recording.accelerometer, accelerometer_units="g",
                    time=np.arange(yaw.size) * 0.1, extra={"yaw_deg": yaw})  # fmt: skip
    levelled = deviation_card(log, Settings(method="deviation", earth_field=EarthField(FIELD_GAUSS * 100)))
    compass = level_heading(recording.magnetometer)
    declination = np.degrees(np.arctan2(FIELD_GAUSS[1], FIELD_GAUSS[0]))
    plain = fit_deviation(compass, (yaw - declination - compass + 180.0) % 360.0 - 180.0)
    eight = np.repeat(np.arange(0.0, 360.0, 45.0), 20)
    swing = simulate_recording(ROVER_SENSOR, attitude=Rotation.from_euler("z", eight[:, None], degrees=True),
                               field_ned=FIELD_GAUSS)  # fmt: skip
    known = SensorLog(swing.magnetometer, time=np.arange(eight.size) * 0.1, extra={"yaw_deg": eight})
    classic = deviation_card(known, Settings(method="deviation", earth_field=EarthField(FIELD_GAUSS * 100)))
    table = np.arange(0.0, 360.0, 15.0)
    print(
        f"\neight headings 45° apart, 20 samples each: largest compass-heading gap {classic.fit.largest_gap_deg:.0f}°, "
        f"card error at its headings {np.abs(classic.card.deviation_deg(table) - true_deviation_deg(table)).max():.3f}° max"
    )
    print(
        f"\nheeling boat (6° to leeward, wind NE): card error RMS {rms(plain.card.deviation_deg(HEADINGS) - truth):.2f}° "
        f"unlevelled, {rms(levelled.card.deviation_deg(HEADINGS) - truth):.3f}° levelled; heeling error in use "
        f"{levelled.tilt['heeling_error_rms_deg']:.2f}° RMS"
    )


def broad(check: bool) -> None:
    data = _harness.shared_data("broad")
    berlin = EarthField.from_model(geomagnetic_field(52.512, 13.327, 50.0, "2020-06-01"))
    print(f"\nBROAD, WMM-2020 at TU Berlin (declination {berlin.geomagnetic.declination_deg:+.2f}°):")
    print("| trial | heading spread raw | calibrated | offset | residual angle RMS | lag estimate |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for path in sorted(data.glob("*.hdf5"))[: 1 if check else None]:
        log = read_log(path)
        result = calibrate(log, Settings(method="orientations", earth_field=berlin, heading_offset=True))
        known = np.isfinite(log.attitude).all(axis=1)
        raw = world_field(log.magnetometer[known], log.attitude[known])
        calibrated = world_field(result.calibration.apply(log.magnetometer[known]), log.attitude[known])
        attitude = result.orientations["attitude"]
        print(
            f"| {path.stem[:2]} | {raw.heading_spread_deg:.2f}° | {calibrated.heading_spread_deg:.2f}° "
            f"| {result.orientations['heading_offset_deg']:+.2f}° | {attitude['residual_angle_rms_deg']:.2f}° "
            f"| {1000 * attitude['lag_estimate_s']:+.1f} ± {1000 * attitude['lag_std_s']:.1f} ms |"
        )


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    with _harness.section(args, __file__, packages=("scipy",)), tempfile.TemporaryDirectory() as folder:
        orientations(Path(folder))
        deviation(Path(folder))
        broad(args.check)


if __name__ == "__main__":
    main()
