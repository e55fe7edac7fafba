"""Run every benchmark script (``benchmarks/*.py`` not starting with ``_``) with ``--check`` or ``--write``.

    python benchmarks/_run_all.py --check     # make bench-check: smallest sizes, nothing written
    python benchmarks/_run_all.py --write     # make bench-write: full sizes, BENCHMARKS.md rewritten

Each script runs in its own interpreter, one after the other; a script that fails (a crash, missing
data it needs) fails the run, after the others have run. Prints each script's time and the total.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def scripts() -> list[Path]:
    return sorted(path for path in HERE.glob("*.py") if not path.name.startswith("_"))


def main(argv: list[str] | None = None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = options.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true")
    mode.add_argument("--write", action="store_true")
    options.add_argument("only", nargs="*", help="script names to run (default: all)")
    args = options.parse_args(argv)
    flag = "--check" if args.check else "--write"
    chosen = [path for path in scripts() if not args.only or path.stem in args.only or path.name in args.only]
    failed: list[str] = []
    times: list[tuple[str, float, str]] = []
    start = time.perf_counter()
    for path in chosen:
        print(f"== {path.name} {flag}  (load {os.getloadavg()[0]:.1f})", flush=True)
        began = time.perf_counter()
        done = subprocess.run([sys.executable, str(path), flag], cwd=HERE.parent, check=False)
        elapsed = time.perf_counter() - began
        status = "ok" if done.returncode == 0 else f"FAILED (exit status {done.returncode})"
        times.append((path.name, elapsed, status))
        if done.returncode:
            failed.append(path.name)
    print(f"\n{'script':28} {'time':>8}  status")
    for name, elapsed, status in times:
        print(f"{name:28} {elapsed:7.1f}s  {status}")
    total = time.perf_counter() - start
    print(f"{len(chosen) - len(failed)} of {len(chosen)} benchmarks ran to the end with {flag} in {total:.0f} s")
    if failed:
        print("failed: " + ", ".join(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
