"""Coverage-guided fuzzing of one reader with atheris (``make fuzz`` runs it for every reader).

``pip install -e '.[fuzz]'`` (atheris ships wheels for CPython on Linux x86-64), then, from
the repository root::

    .venv/bin/python fuzz/atheris_readers.py dataflash -atheris_runs=10000
    .venv/bin/python fuzz/atheris_readers.py ulog -max_total_time=600

The first argument is a format of ``tests/support/fuzz_corpus.SUFFIXES``; the rest go to
libFuzzer. The work folder is ``build/atheris/FORMAT``: its ``corpus`` starts from that
format's valid seed (and keeps what earlier runs found), and a failing input is saved
there as ``crash-*``. rumbo and the parsing libraries' Python code (pyulog, pymavlink,
h5py's Python layer, rosbags, scipy's MAT-file reader) are instrumented, so libFuzzer keeps the inputs that reach
new branches — the hypothesis fuzzers of ``tests/io/test_fuzz_readers.py`` mutate the seeds
blindly. The property is theirs: a SensorLog of finite (N, 3) samples with well-formed signals
beside them (``fuzz_support.check_signals_shape``) or a RumboError with a one-line
message, no numpy warning, within the time limit of :mod:`rumbo.io.bounded` (lowered to
0.5 s here). Any other exception is a crash.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import atheris

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

#: Python modules the readers use; imported here (inside the instrumentation) because
#: rumbo imports them lazily.
LIBRARIES = [
    "pyulog",
    "pymavlink.DFReader",
    "h5py",
    "rosbags.highlevel",
    "rosbags.rosbag2",
    "rosbags.typesys",
    "scipy.io.matlab",
]

with atheris.instrument_imports(include=["rumbo", "pyulog", "pymavlink", "h5py", "rosbags", "scipy.io.matlab"]):
    import numpy as np

    import rumbo.io.bounded
    from rumbo.errors import RumboError
    from rumbo.io import read_log
    from rumbo.io.formats import FORMATS

    for _module in [*(f"rumbo.io.formats.{module}" for module, _ in FORMATS.values()), *LIBRARIES]:
        try:
            importlib.import_module(_module)
        except ImportError:  # that format's extra is not installed; its seed is left out too
            pass

from support.fuzz_corpus import SUFFIXES, build_seeds  # noqa: E402
from support.fuzz_support import check_signals_shape  # noqa: E402

FORMAT_OF = {"dataflash-text": "dataflash", "matlab-v73": "matlab"}


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else ""
    seeds = build_seeds()
    if name not in seeds:
        sys.exit(f"usage: atheris_readers.py FORMAT [libFuzzer options]; FORMAT is one of {', '.join(seeds)}")
    rumbo.io.bounded.BASE_SECONDS = 0.5  # as in tests/io/test_fuzz_readers.py: a healthy seed reads in 30 ms
    folder = ROOT / "build" / "atheris" / name
    corpus = folder / "corpus"
    corpus.mkdir(parents=True, exist_ok=True)
    (corpus / "seed").write_bytes(seeds[name])
    path = folder / f"log{SUFFIXES[name]}"

    def one_input(data: bytes) -> None:
        path.write_bytes(data)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)  # numpy's would reach the user's terminal
                log = read_log(path, format=FORMAT_OF.get(name, name))
        except RumboError as exc:
            if not str(exc) or "\n" in str(exc):
                raise AssertionError(f"empty or multi-line error: {exc!r}") from None
            return
        samples = log.magnetometer
        if not (samples.ndim == 2 and samples.shape[1] == 3 and np.isfinite(samples).all()):
            raise AssertionError("the reader returned non-finite or misshapen samples")
        check_signals_shape(log)  # the signals beside the magnetometer are well formed too

    options = sys.argv[2:]
    if not any(option.startswith("-artifact_prefix=") for option in options):
        options.append(f"-artifact_prefix={folder}/")
    atheris.Setup([sys.argv[0], *options, str(corpus)], one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
