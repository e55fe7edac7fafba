"""``rumbo batch`` on a real Dask LocalCluster (2 worker processes): a mixed fleet with damaged files,
a worker killed mid-batch, resuming after an interruption, and a parser that loops for ever."""

from __future__ import annotations

import logging
import math
import os
import shutil
import signal
import time

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")

import dask
import psutil
import pyarrow.parquet as pq
from distributed import Client, LocalCluster

from rumbo.batch import Plan, find_logs, run_batch
from rumbo.batch.run import LOCAL_CONFIG
from rumbo.batch.store import ResultStore
from rumbo.cli import main
from rumbo.pipeline import Settings

from support.fleet_writer import write_fleet
from support.fuzz_corpus import legacy_dataflash_seed


@pytest.fixture(scope="module")
def client():
    """Two worker processes, one thread each (processes=True: a killed worker is a real process)."""
    with dask.config.set(LOCAL_CONFIG):
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.CRITICAL
        )
    client = Client(cluster)
    yield client
    pids = set(client.run(os.getpid).values())
    client.close()
    cluster.close()
    deadline = time.monotonic() + 10
    while pids and time.monotonic() < deadline:  # every worker process ends with the cluster
        pids = {pid for pid in pids if _alive(pid)}
        time.sleep(0.1)
    assert not pids, f"worker processes left running: {pids}"


def _children() -> set[int]:
    """Child processes, but multiprocessing's resource tracker (which lives as long as this process)."""
    found = set()
    for child in psutil.Process().children(recursive=True):
        try:
            if "resource_tracker" not in " ".join(child.cmdline()):
                found.add(child.pid)
        except psutil.NoSuchProcess:
            continue
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """Four vehicles, 22 flights (CSV; ULog and DataFlash .bin/.log with two compasses), uav-1's offset
    jumping by 20 % of the field before flight 3; a truncated ULog and a junk .bin beside them."""
    folder = tmp_path_factory.mktemp("fleet")
    flights = write_fleet(folder, flights=(8, 6, 5, 3), samples=200, jump=(1, 3, 0.2))
    return folder, flights


def _rows(path):
    return pq.read_table(path).to_pylist()


def test_a_mixed_fleet_with_damaged_files(fleet, tmp_path, capsys):
    """The issue's command: its own local cluster of two workers."""
    folder, flights = fleet
    output, health = tmp_path / "fleet.parquet", tmp_path / "health.parquet"
    before = _children()
    status = main(
        ["batch", str(folder), "-o", str(output), "--workers", "2", "--vehicle-from", "folder"]
        + ["--by", "vehicle", "--merge", "--health", str(health), "-q"]
    )
    out = capsys.readouterr().out
    assert status == 0
    assert _children() <= before  # its cluster's processes are gone
    rows = _rows(output)
    logs = {os.path.basename(row["path"]) for row in rows}
    assert len(logs) == len(flights) + 2
    keys = [(row["content_hash"], row["instance"]) for row in rows]
    assert len(keys) == len(set(keys))  # every log instance exactly once
    expected_rows = sum(1 if flight.format == "csv" else 2 for flight in flights) + 2
    assert len(rows) == expected_rows
    failed = {os.path.basename(row["path"]): row["error"] for row in rows if row["error"]}
    assert set(failed) == {"flight-999.ulg", "flight-998.bin"}
    assert "truncated or damaged" in failed["flight-999.ulg"] and "\n" not in failed["flight-998.bin"]
    by_path = {(row["path"], row["instance"]): row for row in rows}
    for flight in flights:
        for instance, truth in enumerate(flight.offsets):
            row = by_path[(str(flight.path), None if flight.format == "csv" else instance)]
            assert row["format"] == ("csv" if flight.format == "csv" else flight.format.split("-")[0])
            assert row["vehicle"] == flight.vehicle and row["vehicle_source"] == "path"
            fitted = np.array([row[f"hard_iron_offset_{a}"] for a in "xyz"])
            sigma = np.array([row[f"uncertainty_offset_std_{a}"] for a in "xyz"])
            # within 6 standard errors of the truth (DataFlash logs whole milligauss: ±0.5 mG more)
            quantum = 0.0 if flight.format in ("csv", "ulog") else 0.5
            assert np.all(np.abs(fitted - truth) < 6 * sigma + quantum), (flight.path, fitted, truth, sigma)
            assert row["verdict"] in ("good", "marginal") and row["moments"] and len(row["samples"]) == 3 * 200
    # the jump: uav-1 between flight-002 and flight-003, and nowhere else
    steps = _rows(health)
    flagged = [(s["vehicle"], s["previous"], s["current"]) for s in steps if s["step"]]
    assert flagged == [("uav-1", "flight-002.csv", "flight-003.csv")]
    assert "uav-1: flight-002.csv -> flight-003.csv: offset" in out
    assert math.isclose(next(s for s in steps if s["step"])["offset_change_percent"], 20.0, rel_tol=0.05)


def test_a_worker_killed_mid_batch_still_gives_every_log_once(fleet, client, tmp_path):
    folder, flights = fleet
    logs = find_logs([str(folder / "uav-3"), str(folder / "uav-4")], vehicle_from="folder")  # DataFlash: slow to read
    killed = []

    def kill_a_busy_worker(done, total, name):
        if killed:
            return
        processing = {address: keys for address, keys in client.processing().items() if keys}
        if not processing:
            return
        address = next(iter(processing))
        pid = client.run(os.getpid, workers=[address])[address]
        os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; its tasks run again
        killed.append(pid)

    report = run_batch(logs, Plan(Settings()), tmp_path / "f.parquet", client=client, progress=kill_a_busy_worker)
    assert killed, "the batch ended before a worker could be killed"
    rows = report.table.to_pylist()
    assert sorted(os.path.basename(row["path"]) for row in rows if row["instance"] == 0) == sorted(
        os.path.basename(log.path) for log in logs
    )
    assert len(rows) == 2 * len(logs) and not any(row["error"] for row in rows)
    assert len({(row["content_hash"], row["instance"]) for row in rows}) == len(rows)
    assert report.processed == len(logs) and report.duplicates == 0
    client.wait_for_workers(2, timeout=60)
    assert killed[0] not in client.run(os.getpid).values()


def test_resume_after_an_interruption(fleet, client, tmp_path, capsys):
    folder, _ = fleet
    logs = find_logs([str(folder / "uav-1"), str(folder / "uav-2")], vehicle_from="folder")
    output = tmp_path / "f.parquet"
    plan = Plan(Settings())

    def interrupt_after_five(done, total, name):
        if done == 5:
            raise KeyboardInterrupt

    first = run_batch(logs, plan, output, client=client, progress=interrupt_after_five)
    assert first.interrupted and 5 <= first.processed < len(logs)
    assert output.exists() and not ResultStore(output).parts()
    kept = {row["path"] for row in _rows(output)}
    assert len(kept) == first.processed

    # again, from the command line on the same cluster (--scheduler): only the rest is processed
    address = client.scheduler_info()["address"]
    assert (
        main(
            [
                "batch",
                *(log.path for log in logs),
                "-o",
                str(output),
                "--scheduler",
                address,
                "-q",
                "--vehicle-from",
                "folder",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert f"{len(logs) - first.processed} processed" in out and f"{first.processed} unchanged" in out
    rows = _rows(output)
    assert sorted({row["path"] for row in rows}) == sorted(os.path.abspath(log.path) for log in logs)
    assert len({(row["content_hash"], row["instance"]) for row in rows}) == len(rows)

    # a copy of a done log under another name is known by its content; a copy within one run is kept once
    copies = tmp_path / "copies"
    copies.mkdir()
    shutil.copy(folder / "uav-1" / "flight-000.csv", copies / "renamed.csv")
    shutil.copy(folder / "uav-1" / "flight-001.csv", copies / "new.csv")
    shutil.copy(folder / "uav-1" / "flight-001.csv", copies / "new-again.csv")
    (copies / "new.csv").write_text((copies / "new.csv").read_text() + "\n")  # new content
    (copies / "new-again.csv").write_bytes((copies / "new.csv").read_bytes())
    third = run_batch(find_logs([str(copies)]), plan, output, client=client)
    assert (third.already_done, third.processed, third.duplicates) == (1, 1, 1)
    assert len(_rows(output)) == len(rows) + 1


def test_rows_left_by_a_killed_run_are_taken_in(fleet, client, tmp_path):
    """A run killed outright (no chance to consolidate) leaves part files; the next run keeps them."""
    folder, _ = fleet
    logs = find_logs([str(folder / "uav-1")], vehicle_from="folder")
    output = tmp_path / "f.parquet"
    plan = Plan(Settings())
    done = run_batch(logs[:3], plan, tmp_path / "scratch.parquet", workers=0).table.to_pylist()
    ResultStore(output).append(done)  # what the killed run had written
    report = run_batch(logs, plan, output, client=client)
    assert report.unchanged == 3 and report.processed == len(logs) - 3
    assert len(_rows(output)) == len(logs) and not ResultStore(output).parts()


def test_a_parser_that_loops_is_stopped_on_the_worker(client, tmp_path):
    legacy_dataflash_seed(tmp_path / "legacy.bin")
    seed = (tmp_path / "legacy.bin").read_bytes()
    path = tmp_path / "loops.bin"
    path.write_bytes(seed[:271] + seed[491:538] + seed[271:])  # pymavlink never returns (tests/io/test_fuzz_readers.py)
    report = run_batch(find_logs([str(path)]), Plan(Settings(), seconds=2.0), tmp_path / "f.parquet", client=client)
    (row,) = report.table.to_pylist()
    assert "did not finish within 2 s" in row["error"]


def test_the_workers_keep_the_allocator_and_one_thread_each(client):
    # Dask's default trims glibc's heap at every 64 KiB freed, which cost a worker's logs 9 % more
    # CPU (BENCHMARKS.md); the local cluster leaves the allocator alone and keeps one BLAS thread.
    environments = client.run(
        lambda: {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS")}
    )
    assert environments and all(
        e == {"MALLOC_TRIM_THRESHOLD_": None, "OPENBLAS_NUM_THREADS": "1"} for e in environments.values()
    )
