"""The simulator's gyroscope against its attitude sequences and closed forms, and the motors'
current-dependent field by construction."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.errors import InputError
from rumbo.sim import (
    Gyroscope,
    Magnetometer,
    Motors,
    body_rates,
    flight_attitude,
    flight_throttle,
    integrate_rates,
    recording_columns,
    simulate_recording,
)


@pytest.mark.parametrize("path", ["tumble", "flight"])
def test_integrating_the_noise_free_rates_gives_back_the_attitudes(path):
    recording = simulate_recording(Magnetometer(), n=3000, attitude=path, gyroscope=Gyroscope(), rate_hz=100.0)
    again = integrate_rates(recording.attitude[0], recording.gyroscope, 100.0)
    # The zero-order hold is the reading's definition: only rounding (3000 products of
    # unit quaternions, ~1e-16 each) separates the two.
    assert (again.inv() * recording.attitude).magnitude().max() < 1e-11


def test_a_coning_motion_reads_its_constant_body_rate():
    # R(t) = Rz(Ωt)·Ry(β): the body turns at Ω about world down, a constant body rate
    # Ω·(−sin β, 0, cos β), so the forward difference is exact.
    omega, beta, rate_hz = 1.3, np.radians(25.0), 50.0
    t = np.arange(200) / rate_hz
    attitude = Rotation.from_euler("z", omega * t[:, None]) * Rotation.from_euler("y", [beta])
    expected = omega * np.array([-np.sin(beta), 0.0, np.cos(beta)])
    np.testing.assert_allclose(body_rates(attitude, rate_hz), np.tile(expected, (200, 1)), atol=1e-12)


def test_an_oscillation_reads_the_mean_rate_of_each_interval():
    # Roll φ(t) = A sin(wt): the reading at k is (φ(t_k+dt) − φ(t_k))/dt, which is the rate at
    # the interval's middle times sinc(w dt / 2): a closed form, and second order in dt.
    amplitude, w, rate_hz = 0.6, 2.0, 100.0
    dt = 1 / rate_hz
    t = np.arange(500) * dt
    rates = body_rates(Rotation.from_euler("x", (amplitude * np.sin(w * t))[:, None]), rate_hz)
    middle = t[:-1] + dt / 2
    exact = amplitude * w * np.cos(w * middle) * np.sin(w * dt / 2) / (w * dt / 2)
    np.testing.assert_allclose(rates[:-1, 0], exact, atol=1e-10)
    assert np.abs(rates[:-1, 0] - amplitude * w * np.cos(w * middle)).max() <= amplitude * w * (w * dt) ** 2 / 24


def test_bias_and_white_noise():
    attitude = flight_attitude(20_000, rate_hz=200.0, seed=2)
    gyroscope = Gyroscope(bias=(0.02, -0.01, 0.005), noise=0.004)
    error = gyroscope.read(attitude, 200.0, np.random.default_rng(5)) - body_rates(attitude, 200.0)
    # The mean of 20 000 draws of σ = 0.004 is within 4σ/√N = 1.1e-4 of the bias; the sample
    # standard deviation within 4·σ/√(2N) = 2 % of σ.
    np.testing.assert_allclose(error.mean(axis=0), gyroscope.bias, atol=4 * 0.004 / np.sqrt(20_000))
    np.testing.assert_allclose(error.std(axis=0, ddof=1), 0.004, rtol=4 / np.sqrt(2 * 20_000))


def test_the_flight_path_keeps_its_documented_angular_acceleration():
    rates = body_rates(flight_attitude(200 * 120, rate_hz=200.0, seed=3), 200.0)
    acceleration = np.linalg.norm(np.diff(rates, axis=0), axis=1) * 200.0
    assert acceleration.max() < 0.5


def test_the_motor_field_is_added_by_construction():
    throttle = flight_throttle(2000, rate_hz=50.0, seed=4)
    vector = np.array([3.0, -1.5, 6.0])  # counts per ampere
    motors = Motors(field_per_ampere=vector, idle_current=0.8, max_current=30.0, exponent=1.5)
    sensor = Magnetometer(hard_iron=(20.0, 0.0, 0.0), gain=9.2, noise=1.0)
    with_field = simulate_recording(sensor, n=2000, attitude="flight", motors=motors, throttle=throttle, seed=9)
    quiet = Motors(field_per_ampere=(0.0, 0.0, 0.0), idle_current=0.8, max_current=30.0)
    without = simulate_recording(sensor, n=2000, attitude="flight", motors=quiet, throttle=throttle, seed=9)
    current = 0.8 + (30.0 - 0.8) * throttle**1.5
    np.testing.assert_allclose(with_field.current, current, rtol=1e-15)
    np.testing.assert_allclose(with_field.magnetometer - without.magnetometer, np.outer(current, vector), atol=1e-9)
    np.testing.assert_array_equal(with_field.current_field, vector)
    # The calibration is the one at zero current, the same with and without the motors' field.
    np.testing.assert_array_equal(with_field.truth.hard_iron_offset, without.truth.hard_iron_offset)
    np.testing.assert_array_equal(with_field.truth.soft_iron_matrix, without.truth.soft_iron_matrix)


def test_a_flight_throttle_profile():
    throttle = flight_throttle(5000, rate_hz=50.0, seed=1)
    assert (throttle >= 0).all() and (throttle <= 1).all()
    assert (throttle[:300] == 0).all() and (throttle[-300:] == 0).all()  # on the ground: 8 % of each end
    assert 0.3 < np.median(throttle[1000:4000]) < 0.6
    recording = simulate_recording(Magnetometer(), n=5000, attitude="flight", motors=Motors(), seed=1)
    assert recording.throttle.shape == (5000,) and recording.current.min() == pytest.approx(0.5)


def test_columns_and_refusals():
    recording = simulate_recording(Magnetometer(), n=50, attitude="flight", gyroscope=Gyroscope(), motors=Motors())
    columns = recording_columns(recording)
    assert {"gx", "gy", "gz", "current", "throttle"} <= set(columns)
    plain = recording_columns(simulate_recording(Magnetometer(), n=50))
    assert not {"gx", "current"} & set(plain)
    with pytest.raises(InputError, match="one value per sample"):
        simulate_recording(Magnetometer(), n=50, motors=Motors(), throttle=np.zeros(10))
    with pytest.raises(InputError, match="from 0 to 1"):
        simulate_recording(Magnetometer(), n=3, motors=Motors(), throttle=np.array([0.0, 2.0, 0.5]))
    with pytest.raises(InputError, match="noise"):
        Gyroscope(noise=-1.0).read(recording.attitude, 50.0, np.random.default_rng())
