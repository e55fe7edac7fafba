"""A simulated fleet's logs in several formats, with known truth: for ``rumbo batch``'s tests and benchmark.

Each vehicle flies one autopilot (one format) and logs several flights, each a simulated
recording of a hand-tumbled sensor (:func:`rumbo.sim.simulate_recording`, 10 Hz): CSV in counts
(``mx,my,mz,ax,ay,az``), PX4 ULog in gauss with two magnetometers (``multi_id`` 0 and 1),
ArduPilot DataFlash (binary ``.bin`` or text ``.log``) in milligauss with two compasses.
A vehicle's hard-iron offset can jump before one of its flights (a new battery lead); a
damaged file can be added beside the others.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rumbo.io import write_delimited
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

from support.dataflash_writer import write_bin, write_text
from support.ulog_writer import SENSOR_ACCEL, SENSOR_MAG, write_ulog

#: Format of each vehicle, in turn: (name, suffix, raw units per µT, noise in raw units, instances).
FORMATS = {
    "csv": (".csv", 9.2, 1.0, 1),
    "ulog": (".ulg", 0.01, 0.0015, 2),
    "dataflash": (".bin", 10.0, 1.0, 2),
    "dataflash-text": (".log", 10.0, 1.0, 2),
}
RATE_HZ = 10.0
G = 9.80665


@dataclasses.dataclass(frozen=True)
class Flight:
    """One written log and its truth."""

    path: Path
    vehicle: str
    index: int
    format: str
    offsets: tuple[np.ndarray, ...]  # true hard-iron offset of each instance, raw units


def _sensor(rng: np.random.Generator, gain: float, noise: float, offset: np.ndarray) -> Magnetometer:
    return Magnetometer(
        hard_iron=tuple(offset),
        scale=tuple(1.0 + rng.normal(0, 0.03, 3)),
        nonorthogonality_deg=tuple(rng.normal(0, 0.5, 3)),
        gain=gain,
        noise=noise,
    )


def _write_csv(path: Path, recordings, _: int) -> None:
    rec = recordings[0]
    columns = {"t": rec.time}
    columns.update({f"m{a}": rec.magnetometer[:, i] for i, a in enumerate("xyz")})
    columns.update({f"a{a}": rec.accelerometer[:, i] for i, a in enumerate("xyz")})
    write_delimited(path, columns)


def _write_ulog(path: Path, recordings, start_us: int) -> None:
    n = len(recordings[0].magnetometer)
    stamps = (start_us + np.arange(n) * 1e6 / RATE_HZ).astype(np.uint64)
    topics = []
    for instance, rec in enumerate(recordings):
        data = {"timestamp": stamps, "timestamp_sample": stamps, "device_id": np.full(n, 396825 + instance, np.uint32)}
        data.update({a: rec.magnetometer[:, i].astype(np.float32) for i, a in enumerate("xyz")})
        data.update(temperature=np.zeros(n, np.float32), error_count=np.zeros(n, np.uint32))
        topics.append(("sensor_mag", instance, SENSOR_MAG, data))
    accel = {"timestamp": stamps, "timestamp_sample": stamps, "device_id": np.full(n, 1, np.uint32)}
    accel.update({a: (recordings[0].accelerometer[:, i] * G).astype(np.float32) for i, a in enumerate("xyz")})
    accel["temperature"] = np.zeros(n, np.float32)
    topics.append(("sensor_accel", 0, SENSOR_ACCEL, accel))
    write_ulog(path, topics)


def _dataflash_messages(recordings, start_us: int) -> list:
    ofs = (12, -7, 4)  # ArduPilot's own offsets, logged in MAG and undone by the reader
    messages = [("PARM", [0, f"COMPASS_DIA{s}_{a}", 1.0]) for s in ("", "2") for a in "XYZ"]
    for i in range(len(recordings[0].magnetometer)):
        t = int(start_us + i * 1e6 / RATE_HZ)
        acc = recordings[0].accelerometer[i] * G
        messages.append(("IMU", [t - 2000, 0, 0.0, 0.0, 0.0, *map(float, acc), 0, 0, 25.0, 1, 1, 400, 400]))
        for instance, rec in enumerate(recordings):
            logged = [int(round(v + o)) for v, o in zip(rec.magnetometer[i], ofs)]
            messages.append(("MAG", [t, instance, *logged, *ofs, 0, 0, 0, 1, t]))
    return messages


def _write_dataflash(path: Path, recordings, start_us: int) -> None:
    write_bin(path, _dataflash_messages(recordings, start_us))


def _write_dataflash_text(path: Path, recordings, start_us: int) -> None:
    write_text(path, _dataflash_messages(recordings, start_us))


WRITERS = {
    "csv": _write_csv,
    "ulog": _write_ulog,
    "dataflash": _write_dataflash,
    "dataflash-text": _write_dataflash_text,
}


def write_fleet(
    folder: Path,
    *,
    vehicles: Sequence[str] = ("csv", "ulog", "dataflash", "dataflash-text"),
    flights: int | Sequence[int] = 6,
    samples: int = 300,
    jump: tuple[int, int, float] | None = (1, 3, 0.2),
    damaged: bool = True,
    seed: int = 0,
) -> list[Flight]:
    """Write ``flights`` logs of each vehicle (one format each, ``uav-1``, ``uav-2``, ... as folders;
    ``flights``: one count for all, or one per vehicle).

    ``jump = (vehicle number, flight, fraction of the field)``: that vehicle's first compass's
    offset moves by that share of the field along x from that flight on. ``damaged``: a
    truncated ULog and a file of junk bytes join the first vehicles' folders.
    """
    rng = np.random.default_rng(seed)
    counts = [flights] * len(vehicles) if isinstance(flights, int) else list(flights)
    written = []
    for number, (kind, count) in enumerate(zip(vehicles, counts), start=1):
        suffix, gain, noise, instances = FORMATS[kind]
        vehicle = f"uav-{number}"
        (folder / vehicle).mkdir(parents=True, exist_ok=True)
        base = [rng.normal(0, 20, 3) * gain for _ in range(instances)]
        sensors = [_sensor(rng, gain, noise, b) for b in base]
        for flight in range(count):
            offsets = [np.array(b, dtype=float) for b in base]
            if jump is not None and jump[0] == number and flight >= jump[1]:
                offsets[0] = offsets[0] + np.array([jump[2] * 23.0 * gain, 0.0, 0.0])
            recordings = [
                simulate_recording(
                    dataclasses.replace(sensor, hard_iron=tuple(offset)),
                    n=samples,
                    attitude="tumble",
                    accelerometer=Accelerometer(noise=0.002),
                    rate_hz=RATE_HZ,
                    seed=int(rng.integers(1 << 31)),
                )
                for sensor, offset in zip(sensors, offsets)
            ]
            path = folder / vehicle / f"flight-{flight:03d}{suffix}"
            WRITERS[kind](path, recordings, 1_000_000 + flight * 10_000)
            written.append(Flight(path, vehicle, flight, kind, tuple(offsets)))
    if damaged:
        _write_ulog(
            folder / "uav-1" / "flight-999.ulg",
            [simulate_recording(Magnetometer(), n=20, accelerometer=Accelerometer())],
            0,
        )
        blob = (folder / "uav-1" / "flight-999.ulg").read_bytes()
        (folder / "uav-1" / "flight-999.ulg").write_bytes(blob[:150])
        (folder / "uav-2" / "flight-998.bin").write_bytes(bytes(rng.integers(0, 256, 600, dtype=np.uint8)))
    return written


def write_csv_flights(folder: Path, offsets: Sequence[Sequence[float]], n: int = 300) -> list[Path]:
    """One vehicle's CSV flights (``folder/uav-1/flight-NN.csv``), one per hard-iron offset (counts)."""
    sensor = Magnetometer(scale=(1.0, 1.04, 0.97), nonorthogonality_deg=(0.5, -0.3, 0.2), gain=9.2, noise=1.0)
    paths = []
    for k, offset in enumerate(offsets):
        rec = simulate_recording(
            dataclasses.replace(sensor, hard_iron=tuple(offset)),
            n=n,
            attitude="tumble",
            accelerometer=Accelerometer(noise=0.002),
            rate_hz=RATE_HZ,
            seed=k,
        )
        path = folder / "uav-1" / f"flight-{k:02d}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        _write_csv(path, [rec], 0)
        paths.append(path)
    return paths
