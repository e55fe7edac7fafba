"""``rumbo batch`` throughput: a plain loop against Dask with one and two workers, on 1 000 simulated logs.

The fleet: 50 vehicles of 20 flights each, half logging CSV (counts; one magnetometer)
and half PX4 ULog (gauss; two magnetometers, so two rows a log), 300 samples a flight of
a hand-tumbled board at 10 Hz (``tests/support/fleet_writer.py``). Each configuration calibrates
every log into a fresh Parquet file, after one log of each format has been read in the
process that will read the rest (imports and first calls are not timed), with :func:`rumbo.batch.run_batch`, the same function
``rumbo batch`` runs:

- **plain loop**: ``workers=0``, :func:`rumbo.batch.work.process_logs` in this process;
- **Dask, 1 worker** and **Dask, 2 workers**: a ``LocalCluster`` of worker processes (one
  thread each), started and warmed up (rumbo imported on every worker) before the clock
  starts; the start-up is reported on its own.

It prints logs per second and CPU seconds (of this process, which runs the scheduler of a
local cluster, and of the workers and their nannies), each
Dask run's wall-clock and CPU time over the plain loop's (the overhead at one worker: on a
machine shared with other work the wall clock also measures the others' load, the CPU
time does not), each worker's peak resident memory (``ru_maxrss``), and the workers' resident
memory after 10 %, 50 % and 100 % of the two-worker run (bounded: it does not grow with
the logs). ``--repeat`` runs the plain loop and the one-worker cluster again, alternately,
so the machine's load drifts across both.

Run: ``.venv/bin/python benchmarks/batch.py [--logs 1000] [--repeat 1] [--folder DIR]`` (``--check``: 40 logs;
``--write``: 1 000 logs, ``--repeat 2``, into BENCHMARKS.md); and
``.venv/bin/python benchmarks/batch.py --fleet-folder logs/`` writes the mixed demo folder
of docs/batch.md (CSV, ULog, DataFlash .bin and .log, a damaged file, a jump) and exits.
"""

from __future__ import annotations

import logging
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the fleet writer and the ULog/DataFlash writers the tests use
sys.path.insert(0, str(ROOT / "benchmarks"))
import _harness  # noqa: E402

from rumbo.batch import Plan, find_logs, run_batch  # noqa: E402
from rumbo.batch.run import LOCAL_CONFIG  # noqa: E402
from rumbo.pipeline import Settings  # noqa: E402

from support.fleet_writer import write_fleet  # noqa: E402


def say(text: str, flush: bool = True) -> None:
    """One line of the result, as a Markdown list item."""
    print(f"- {text}", flush=flush)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _rss_mb() -> float:
    import psutil

    return psutil.Process().memory_info().rss / 2**20


def _write(folder: Path, logs: int) -> None:
    vehicles = max(1, logs // 20)
    write_fleet(folder, vehicles=("csv", "ulog") * (vehicles // 2) + ("csv",) * (vehicles % 2), flights=logs // vehicles,
                samples=300, jump=(1, 10, 0.2), damaged=False)  # fmt: skip


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _worker_cpu() -> float:
    """CPU seconds of a worker process and of its nanny (the process that watches and restarts it)."""
    import psutil

    own = _cpu()
    nanny = psutil.Process(os.getppid()).cpu_times()
    return own + nanny.user + nanny.system


def _plain(logs, output: Path) -> dict:
    started, cpu = time.perf_counter(), _cpu()
    report = run_batch(logs, Plan(Settings()), output, workers=0)
    return {"seconds": time.perf_counter() - started, "cpu": _cpu() - cpu, "rows": report.rows}


def _warm_up(logs) -> None:
    """Import and run once everything a log of each format needs (readers, fits, assessment)."""
    from rumbo.batch.work import process_logs

    process_logs(logs, Plan(Settings()))


def _dask(logs, output: Path, workers: int, warm, memory: list | None = None) -> dict:
    import dask
    from distributed import Client, LocalCluster

    started = time.perf_counter()
    with dask.config.set(LOCAL_CONFIG):  # what rumbo batch --workers N sets
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.CRITICAL)  # fmt: skip
    with cluster, Client(cluster) as client:
        client.run(_warm_up, warm)  # every worker reads one log of each format first, as the plain loop's process did
        startup = time.perf_counter() - started
        marks = {len(logs) // 10, len(logs) // 2}

        def progress(done, total, name):
            if memory is not None and done in marks:
                memory.append((done, sorted(client.run(_rss_mb).values())))

        workers_cpu = sum(client.run(_worker_cpu).values())
        started, cpu = time.perf_counter(), _cpu()
        report = run_batch(logs, Plan(Settings()), output, client=client, progress=progress)
        seconds, cpu = time.perf_counter() - started, _cpu() - cpu
        workers_cpu = sum(client.run(_worker_cpu).values()) - workers_cpu
        peaks = sorted(client.run(_peak_rss_mb).values())
        if memory is not None:
            memory.append((len(logs), sorted(client.run(_rss_mb).values())))
    return {"seconds": seconds, "startup": startup, "rows": report.rows, "peaks": peaks, "cpu": cpu + workers_cpu,
            "client_cpu": cpu}  # fmt: skip


def _line(name: str, run: dict, logs: int, plain: dict | None) -> str:
    text = f"{name:<16} {run['seconds']:7.1f} s  {logs / run['seconds']:6.1f} logs/s  CPU {run['cpu']:6.1f} s"
    if plain is not None:
        text += (
            f"  wall x{run['seconds'] / plain['seconds']:.3f}, CPU x{run['cpu'] / plain['cpu']:.3f} of the plain loop"
        )
        text += f" (client and scheduler {run['client_cpu']:.1f} s; start-up {run['startup']:.1f} s;"
        text += f" worker peak RSS {', '.join(f'{p:.0f}' for p in run['peaks'])} MB)"
    return text


def main() -> None:
    parser = _harness.parser(__doc__)
    parser.add_argument("--logs", type=int, help="simulated logs (default 1000; 40 with --check)")
    parser.add_argument("--repeat", type=int, help="times to run the plain loop and the 1-worker cluster (default 1)")
    parser.add_argument("--folder", type=Path, help="keep the simulated fleet here (written when missing)")
    parser.add_argument("--fleet-folder", type=Path, help="only write the mixed demo folder here and exit")
    args = parser.parse_args()
    args.logs = args.logs or (40 if args.check else 1000)  # 40: two vehicles, one CSV and one ULog
    args.repeat = args.repeat or (2 if args.write else 1)
    if args.fleet_folder is not None:
        flights = write_fleet(args.fleet_folder, vehicles=("csv", "ulog", "dataflash", "dataflash-text"),
                              flights=(8, 6, 5, 3), samples=300, jump=(1, 3, 0.2))  # fmt: skip
        print(f"wrote {len(flights)} flights of 4 vehicles and 2 damaged files in {args.fleet_folder}")
        print("uav-1's offset jumps by 20 % of the field between flight-002.csv and flight-003.csv")
        return
    with (
        _harness.section(args, __file__, packages=("dask", "distributed", "pyarrow")),
        tempfile.TemporaryDirectory() as scratch,
    ):
        folder = args.folder or Path(scratch) / "fleet"
        if not folder.exists():
            started = time.perf_counter()
            _write(folder, args.logs)
            print(f"fleet written in {time.perf_counter() - started:.1f} s", file=sys.stderr, flush=True)
        logs = find_logs([str(folder)], vehicle_from="folder")
        say(f"{len(logs)} logs ({sum(log.size for log in logs) / 2**20:.1f} MiB); {os.cpu_count()} CPUs", flush=True)
        warm = [next(log for log in logs if log.path.endswith(suffix)) for suffix in (".csv", ".ulg")]
        _warm_up(warm)
        plain, one = [], []
        for k in range(args.repeat):
            say(f"load average {os.getloadavg()[0]:.1f}", flush=True)
            plain.append(_plain(logs, Path(scratch) / f"plain-{k}.parquet"))
            say(_line("plain loop", plain[-1], len(logs), None) + f"  ({plain[-1]['rows']} rows)", flush=True)
            one.append(_dask(logs, Path(scratch) / f"one-{k}.parquet", 1, warm))
            say(_line("Dask, 1 worker", one[-1], len(logs), plain[-1]), flush=True)
        memory: list = []
        say(f"load average {os.getloadavg()[0]:.1f}", flush=True)
        two = _dask(logs, Path(scratch) / "two.parquet", 2, warm, memory)
        say(_line("Dask, 2 workers", two, len(logs), plain[-1]), flush=True)
        wall = [run["seconds"] / base["seconds"] - 1.0 for run, base in zip(one, plain)]
        cpu = [run["cpu"] / base["cpu"] - 1.0 for run, base in zip(one, plain)]
        say(f"Dask overhead at 1 worker: wall {', '.join(f'{100 * o:+.1f} %' for o in wall)}; "
              f"CPU {', '.join(f'{100 * o:+.1f} %' for o in cpu)} (target <= +10 %)")  # fmt: skip
        say(f"speed-up of 2 workers over 1: x{min(r['seconds'] for r in one) / two['seconds']:.2f}")
        for done, values in memory:
            say(f"2 workers after {done:5d} logs: RSS {', '.join(f'{v:.0f}' for v in values)} MB")


if __name__ == "__main__":
    main()
