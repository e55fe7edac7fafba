"""The live fit against the pipeline on every sample, save against ``rumbo fit``, the page's message."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import SensorLog
from rumbo.io.lines import Sample
from rumbo.live.guidance import next_turns, occupancy
from rumbo.live.livefit import align, fit_message, refit
from rumbo.live.saving import export_calibration, save_calibration
from rumbo.live.session import Session
from rumbo.live.sources import SimulatedSource
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, simulate_recording


def _filled(session, recording, batch=64):
    acc = recording.accelerometer
    rows = [(float(t), Sample(tuple(m), tuple(a))) for t, m, a in zip(recording.time, recording.magnetometer, acc)]
    for start in range(0, len(rows), batch):
        session.add(rows[start : start + batch])
    return session


@pytest.fixture(scope="module")
def recording():
    return simulate_recording(
        SEED_MAGNETOMETER, n=9000, attitude="tumble", accelerometer=Accelerometer(noise=0.004), rate_hz=100.0, seed=7
    )


def test_the_live_fit_uses_every_sample(tmp_path, recording):
    """Thinned for the numbers, but the calibration is the pipeline's on all 9000 samples."""
    session = _filled(Session(tmp_path, keep_rows=1000), recording)
    fit = refit(session.snapshot(), Settings())
    assert fit.stride == 16 and fit.error == ""
    whole = calibrate(SensorLog(recording.magnetometer, accelerometer=recording.accelerometer, time=recording.time))
    live, every = fit.result.calibration, whole.calibration
    # the same moments summed in another order: equal to rounding (the fit is well conditioned here)
    np.testing.assert_allclose(live.hard_iron_offset, every.hard_iron_offset, rtol=0, atol=1e-9 * 212)
    np.testing.assert_allclose(live.soft_iron_matrix, every.soft_iron_matrix, rtol=1e-9)
    assert live.method == every.method and fit.result.verdict == whole.verdict == "good"


def test_too_few_samples_is_a_wait_not_an_error(tmp_path, recording):
    session = Session(tmp_path)
    session.add([(0.0, Sample((1.0, 2.0, 3.0), (0.0, 0.0, -1.0)))])
    fit = refit(session.snapshot(), Settings())
    assert fit.result is None and fit.error.startswith("waiting for samples")
    assert fit_message(fit)["error"] == fit.error


def test_save_is_rumbo_fit_on_the_session_csv(tmp_path, recording):
    session = _filled(Session(tmp_path / "live"), recording)
    saved = save_calibration(session, Settings(method="diagonal"), ["--method", "diagonal"])
    out = tmp_path / "fit.json"
    assert main(["fit", str(session.csv_path), "--method", "diagonal", "-o", str(out), "--quiet"]) == 0
    assert saved.path.read_text() == out.read_text()  # the very same document, byte for byte
    assert saved.command == f"rumbo fit {session.csv_path} --method diagonal"
    for name in ("c-header", "matlab", "uquad"):  # ArduPilot, PX4 and NXP need a field unit, not counts
        path, text = export_calibration(session, saved, name)
        exported = tmp_path / f"exported-{name}"
        assert main(["export", str(saved.path), "--format", name, "-o", str(exported)]) == 0
        assert path.parent == session.folder and text == path.read_text() == exported.read_text()


def test_save_while_streaming_fits_the_rows_on_disk_then(tmp_path, recording):
    session = _filled(Session(tmp_path / "live"), recording)
    saved = save_calibration(session, Settings())
    _filled(session, recording)  # more samples after the save
    head = tmp_path / "head.csv"
    head.write_text("".join(session.csv_path.read_text().splitlines(keepends=True)[: saved.rows + 1]))
    out = tmp_path / "fit.json"
    assert main(["fit", str(head), "-o", str(out), "--quiet"]) == 0
    document = json.loads(out.read_text())
    assert saved.rows == len(recording.magnetometer)
    assert {**saved.document, "source": ""} == {**document, "source": ""}


def test_the_alignment_status_says_why_not_then_aligns(tmp_path, recording):
    session = _filled(Session(tmp_path / "a"), recording)  # a tumble that never pauses
    status = align(session.snapshot(), Settings())
    assert not status["ok"] and "quasi-static" in status["message"]
    source = SimulatedSource(rate_hz=100.0, duration_s=60.0, seed=3)  # a hand tumble with pauses
    paused = Session(tmp_path / "b")
    for times, samples in source.blocks():
        paused.add(list(zip(times.tolist(), samples)))
    status = align(paused.snapshot(), Settings())
    assert status["ok"], status
    # the simulated sensor is mounted about 3.4° off the body axes (SEED_MAGNETOMETER's misalignment)
    assert 2.0 < status["angle_deg"] < 5.0


def test_the_message_has_what_the_page_draws(tmp_path, recording):
    session = _filled(Session(tmp_path), recording)
    fit = refit(session.snapshot(), Settings())
    message = fit_message(fit)
    assert message["verdict"] == "good" and message["coverage"]["fraction"] == 1.0
    assert message["turns"] == [] and message["disturbances"] == []
    calibration = fit.result.calibration
    # the ellipsoid maps the unit sphere onto the raw samples: raw = offset + E u
    u = calibration.apply(recording.magnetometer[:50]) / calibration.field_strength
    ellipsoid = np.array(message["calibration"]["ellipsoid"])
    np.testing.assert_allclose(
        np.array(message["calibration"]["offset"]) + u @ ellipsoid.reshape(3, 3).T, recording.magnetometer[:50]
    )
    assert json.dumps(message)  # JSON as it is


def test_the_next_turns_name_the_missing_side_in_the_board_words():
    u = np.random.default_rng(2).normal(size=(6000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    never_top = u[u[:, 2] > -0.4]  # the field never out of the top (-z)
    turns = next_turns(occupancy(never_top), inclination_deg=-40.0)
    assert turns[0].words == "top toward north"
    assert "40° up" in turns[0].advice
    assert next_turns(occupancy(never_top), inclination_deg=65.0)[0].words == "top down"


def test_the_simpler_models_are_weighed_every_few_seconds_and_their_advice_kept(tmp_path, monkeypatch):
    """Refits twice a second weigh the simpler models at most every ADVICE_EVERY_S (the most
    costly part of a refit while coverage is poor), and show the advice found in between."""
    from rumbo.live import controller as live_controller
    from rumbo.live.controller import Controller
    from rumbo.live.livefit import ADVICE_EVERY_S
    from rumbo.sim import Magnetometer

    sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.3)  # a sphere is the true model
    vehicle = simulate_recording(
        sensor, n=2000, attitude="vehicle", max_tilt_deg=45.0, accelerometer=Accelerometer(), seed=8
    )
    controller = Controller(_filled(Session(tmp_path), vehicle), SimulatedSource(), Settings())
    asked = []

    def spy(snapshot, settings, simpler=True):
        asked.append(simpler)
        return refit(snapshot, settings, simpler)

    monkeypatch.setattr(live_controller, "refit", spy)
    controller._refit()
    first = controller.fit["warnings"]
    assert asked == [True] and any("a sphere fit is safer than the ellipsoid fit" in w for w in first)
    controller._refit()
    controller._refit()
    advice = controller._advice[2]
    assert asked[1:] == [advice, advice] and advice.method == "sphere"
    assert controller.fit["warnings"] == first  # the same advice shown, not weighed again
    segment, when, _ = controller._advice
    controller._advice = (segment, when - ADVICE_EVERY_S, advice)  # five seconds later
    controller._refit()
    assert asked[-1] is True
    controller.session.reset()  # a new segment is weighed at once
    controller.session.add([(0.0, Sample((1.0, 2.0, 3.0), (0.0, 0.0, -1.0)))])
    controller._refit()
    assert asked[-1] is True
