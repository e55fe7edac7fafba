"""The test tiers: which modules only ``make test`` runs."""

from __future__ import annotations

#: The test modules that take most of ``make test``'s time (pytest --durations on a 2-core
#: machine: each spends a second or more compiling C, starting servers, browsers or Dask
#: workers, or running Monte Carlo and fuzz loops). Their tests are marked ``slow``;
#: ``make quick`` runs the rest (``-m "not slow"``).
SLOW_MODULES = {
    "assess/test_motion_uncertainty.py",
    "assess/test_uncertainty_coverage.py",
    "batch/test_batch_cluster.py",
    "c/test_arduino.py",
    "cli/test_cli_first_hour.py",
    "cli/test_cli_report.py",
    "export/test_export_c_header.py",
    "fit/test_fuzz.py",
    "fit/test_motion.py",
    "fit/test_motion_broad.py",
    "fit/test_refine_large.py",
    "interference/test_cli_motors.py",
    "interference/test_flight_logs.py",
    "io/test_bounded.py",
    "io/test_fuzz_readers.py",
    "live/test_live_browser.py",
    "live/test_serial.py",
    "live/test_server.py",
    "orientation/test_fused.py",
    "orientation/test_fused_broad.py",
    "pipeline/test_flight_orientations.py",
    "report/test_browser.py",
    "test_c_library.py",
    "test_implementations.py",
    "test_real_data.py",
}
