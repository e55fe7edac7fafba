"""Streaming CSV logs (rumbo.io.stream) against the whole-file reader, and the streamed `rumbo fit`."""

from __future__ import annotations

import io
import json
import sys
import tracemalloc

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.fit.accumulate import MomentAccumulator
from rumbo.fit.moments import DesignMoments
from rumbo.io import read_delimited, stream, write_delimited
from rumbo.io.stream import stream_csv
from rumbo.pipeline import load as loading
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0, quantise=True)
BACKENDS = ["pyarrow", "numpy"]


@pytest.fixture(params=BACKENDS)
def backend(request, monkeypatch):
    if request.param == "numpy":
        monkeypatch.setattr(stream, "_use_pyarrow", False)
    return request.param


def write_log(path, n, seed=1, attitude="tumble"):
    rec = simulate_recording(SENSOR, n=n, attitude=attitude, seed=seed, accelerometer=Accelerometer(noise=0.01))
    columns = {
        "time": rec.time,
        "MX": rec.magnetometer[:, 0],
        "my": rec.magnetometer[:, 1],
        "mz": rec.magnetometer[:, 2],
    }
    columns.update({"ax": rec.accelerometer[:, 0], "ay": rec.accelerometer[:, 1], "az": rec.accelerometer[:, 2]})
    write_delimited(path, columns)
    return path


def same_moments(a: DesignMoments, b: DesignMoments) -> bool:
    # the same sums in another order and frame: agreement to ~1e-12 of the largest entry
    return bool(np.allclose(a.scatter, b.scatter, rtol=1e-10, atol=1e-10 * b.count) and a.count == b.count)


def test_chunks_give_the_whole_file(tmp_path, backend):
    path = write_log(tmp_path / "log.csv", 3000)
    whole = read_delimited(path)
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(path)], keep_rows=700, block_bytes=16_000)
    assert streamed.backend == backend and streamed.rows == 3000
    assert same_moments(streamed.summary.moments, DesignMoments.from_samples(whole.magnetometer).centred())
    assert streamed.stride == 8  # 3000 rows, doubling until at most 700 are kept
    assert np.array_equal(streamed.thinned.magnetometer, whole.magnetometer[::8])
    assert np.array_equal(streamed.thinned.accelerometer, whole.accelerometer[::8])
    assert np.array_equal(streamed.thinned.time, whole.time[::8])


def test_files_merge(tmp_path, backend):
    a, b = write_log(tmp_path / "a.csv", 1500, seed=1), write_log(tmp_path / "b.csv", 900, seed=2)
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(a), str(b)], block_bytes=20_000)
    joined = np.vstack([read_delimited(a).magnetometer, read_delimited(b).magnetometer])
    assert same_moments(streamed.summary.moments, DesignMoments.from_samples(joined).centred())
    assert np.array_equal(streamed.thinned.magnetometer, joined) and streamed.thinned.time is None


def test_units_are_converted(tmp_path):
    path = write_log(tmp_path / "log.csv", 500)
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(path)], units="uT")
    assert streamed.thinned.magnetometer_units == "uT"


def test_a_stated_counts_size_is_kept(tmp_path, backend):
    path = write_log(tmp_path / "log.csv", 500)
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(path)], units="counts:0.15uT")
    assert streamed.thinned.magnetometer_units == "counts"
    assert streamed.thinned.magnetometer_sensitivity.per_count == 0.15
    united = tmp_path / "united.csv"
    united.write_text("time,MX (uT),my (uT),mz (uT),ax,ay,az\n" + path.read_text().split("\n", 1)[1])
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(united)])  # units in the header: read whole
    assert streamed.backend == "read_delimited" and streamed.thinned.magnetometer_units == "uT"


@pytest.mark.parametrize(
    "text",
    [
        "mx,my,mz\n1,2,3\n# a comment\n4,5,6\n",  # comment lines: read_delimited skips them
        "1 2 3\n4 5 6\n",  # whitespace-separated
        '"mx","my","mz"\n"1","2","3"\n',  # quoted
    ],
)
def test_files_the_fast_path_refuses_are_read_whole(tmp_path, text, backend):
    path = tmp_path / "log.csv"
    path.write_text(text)
    streamed = stream_csv(summary=MomentAccumulator, paths=[str(path)])
    assert np.array_equal(streamed.thinned.magnetometer, read_delimited(path).magnetometer)


@pytest.mark.parametrize(
    "text",
    [
        "mx,my,mz\n1,2,3\n4,x,6\n",
        "mx,my,mz\n1,2,3\n4,nan,6\n",
        "mx,my,mz\n1,2,3\n4,5\n",
        "mx,my\n1,2\n",
        "mx,my,mz\n",
        "",
        "a,b,c,d\n1,2,3,4\n",
    ],
)
def test_errors_are_the_readers(tmp_path, text, backend):
    path = tmp_path / "log.csv"
    path.write_text(text)
    with pytest.raises(FileFormatError) as expected:
        read_delimited(path)
    with pytest.raises(FileFormatError) as got:
        stream_csv(summary=MomentAccumulator, paths=[str(path)])
    assert str(got.value) == str(expected.value)


def test_memory_does_not_grow_with_the_log(tmp_path, backend):
    # tracemalloc sees numpy's arrays (pyarrow's buffers live in its own pool, bounded by
    # block_bytes): the peak is about one chunk plus the thinned copy, not the log.
    peaks = []
    for n in (20_000, 80_000):
        path = write_log(tmp_path / f"log{n}.csv", n, attitude="sphere")
        tracemalloc.start()
        stream_csv(summary=MomentAccumulator, paths=[str(path)], keep_rows=2000, block_bytes=64_000)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    # 80 000 rows × 7 columns of float64 are 4.5 MB; one 64 kB chunk and 2000 kept rows ~0.3 MB
    assert peaks[1] < 1.5e6 and peaks[1] < 2 * peaks[0] + 2e5


def fit_json(argv, capsys):
    status = main(["fit", *map(str, argv), "--json"])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.parametrize("method", ["ellipsoid", "sphere", "diagonal"])
def test_streamed_fit_equals_the_whole_file_fit(tmp_path, capsys, monkeypatch, method):
    a, b = write_log(tmp_path / "a.csv", 2500, seed=1), write_log(tmp_path / "b.csv", 2000, seed=2)
    status, out, _ = fit_json([a, b, "--method", method], capsys)
    whole = json.loads(out)
    monkeypatch.setattr(loading, "STREAM_BYTES", 0)
    status_streamed, out_streamed, err = fit_json([a, b, "--method", method], capsys)
    streamed = json.loads(out_streamed)
    assert status == status_streamed == 0 and err == ""
    assert streamed["streamed"] == {"rows": 4500, "assessed_every": 1, "reader": stream.BACKEND}
    # the same fit from the same moments, summed in another order: ~1e-12 of the 200-count field
    assert np.allclose(streamed["hard_iron_offset"], whole["hard_iron_offset"], rtol=0, atol=1e-9)
    assert np.allclose(streamed["soft_iron_matrix"], whole["soft_iron_matrix"], rtol=1e-9)
    assert_same_quality(streamed, whole, rel=1e-6, abs=1e-9)


def assert_same_quality(document, expected_document, rel, abs):
    """Every entry of the quality sections equal: numbers to ``rel``/``abs``, the rest exactly."""
    got, expected = flat(document["quality"]), flat(expected_document["quality"])
    assert got.keys() == expected.keys()
    for key, value in expected.items():
        if isinstance(value, float):
            assert got[key] == pytest.approx(value, rel=rel, abs=abs), key
        else:
            assert got[key] == value, key


@pytest.mark.skipif(not stream._use_pyarrow, reason="pyarrow is not installed: one reader only")
def test_both_readers_give_the_same_calibration(tmp_path, capsys, monkeypatch):
    """pyarrow's streaming reader and the numpy fallback read the same rows into the same moments (the
    same accumulator, chunk by chunk; only the chunk boundaries differ), so `rumbo fit` reports the same
    calibration and quality from either, to the last digits the sums' order can move."""
    path = write_log(tmp_path / "log.csv", 30_000, seed=4)
    monkeypatch.setattr(loading, "STREAM_BYTES", 0)
    documents = {}
    for reader in ("pyarrow", "numpy"):
        monkeypatch.setattr(stream, "_use_pyarrow", reader == "pyarrow")
        status, out, err = fit_json([path], capsys)
        assert status == 0, err
        documents[reader] = json.loads(out)
        assert documents[reader]["streamed"]["reader"] == reader
    arrow, numpy_ = documents["pyarrow"], documents["numpy"]
    assert np.allclose(arrow["hard_iron_offset"], numpy_["hard_iron_offset"], rtol=0, atol=1e-9)
    assert np.allclose(arrow["soft_iron_matrix"], numpy_["soft_iron_matrix"], rtol=1e-10)
    assert_same_quality(arrow, numpy_, rel=1e-9, abs=1e-12)


def flat(document, prefix=""):
    """Nested JSON as {path: value} with numbers as floats (strings kept)."""
    if isinstance(document, dict):
        return {k: v for key, value in document.items() for k, v in flat(value, f"{prefix}/{key}").items()}
    if isinstance(document, list):
        return {k: v for i, value in enumerate(document) for k, v in flat(value, f"{prefix}/{i}").items()}
    return {prefix: document}


def test_streamed_fit_thins_the_assessment(tmp_path, capsys, monkeypatch):
    path = write_log(tmp_path / "a.csv", 6000)
    monkeypatch.setattr(loading, "STREAM_BYTES", 0)
    monkeypatch.setattr(stream, "KEEP_ROWS", 2000)
    status, out, err = fit_json([path], capsys)
    document = json.loads(out)
    assert status == 0 and document["streamed"]["assessed_every"] == 4
    assert "fitted all 6,000 rows" in err and err.count("\n") == 1
    # noise 2 counts + quantisation, 6000 samples: offset standard error ~0.05 counts; 5 of them
    assert np.abs(np.array(document["hard_iron_offset"]) - SENSOR.hard_iron).max() < 0.25


def test_streamed_fit_bad_input_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(loading, "STREAM_BYTES", 0)
    path = tmp_path / "bad.csv"
    path.write_text("mx,my,mz\n1,2,3\n4,oops,6\n")
    status = main(["fit", str(path)])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and err.startswith("rumbo: error: ") and "line 3" in err


def test_progress_counts_the_bytes_of_all_logs(tmp_path, backend):
    a, b = write_log(tmp_path / "a.csv", 3000, seed=1), write_log(tmp_path / "b.csv", 2000, seed=2)
    calls = []
    stream_csv(
        summary=MomentAccumulator, paths=[str(a), str(b)], block_bytes=16_000, progress=lambda *call: calls.append(call)
    )
    total = a.stat().st_size + b.stat().st_size
    done = [call[1] for call in calls]
    assert len(calls) > 10 and all(call[2] == total for call in calls)
    assert done == sorted(done) and done[-1] == total
    assert [call[0] for call in calls] == sorted(call[0] for call in calls)  # a's chunks, then b's
    assert (str(a), a.stat().st_size, total) in calls


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("quiet", [False, True])
def test_streamed_fit_draws_progress_on_a_terminal_only(tmp_path, monkeypatch, quiet):
    path = write_log(tmp_path / "a.csv", 3000)
    monkeypatch.setattr(loading, "STREAM_BYTES", 0)
    monkeypatch.setattr(stream, "BLOCK_BYTES", 16_000)
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    assert main(["fit", str(path), "--json"] + (["--quiet"] if quiet else [])) == 0
    drawn = terminal.getvalue()
    assert ("reading" in drawn and "a.csv" in drawn) != quiet
    # not a terminal (the other tests): nothing but notes on stderr
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert main(["fit", str(path), "--json"]) == 0 and sys.stderr.getvalue() == ""


def test_several_logs_streamed_and_small_fit_as_their_concatenation(tmp_path, capsys, monkeypatch):
    # A streamed log, a small one, and one the chunk reader refuses (a comment line: read whole
    # by read_delimited): their merged moments fit as the concatenation read in one piece.
    big = write_log(tmp_path / "big.csv", 6000, seed=1)
    small = write_log(tmp_path / "small.csv", 300, seed=2, attitude="sphere")
    commented = tmp_path / "commented.csv"
    lines = write_log(tmp_path / "c.csv", 800, seed=3).read_text().splitlines()
    commented.write_text("\n".join(lines[:2] + ["# operator note: turned the board over"] + lines[2:]) + "\n")
    logs = [big, small, commented]
    joined = np.vstack([read_delimited(path).magnetometer for path in logs])
    whole = tmp_path / "joined.csv"
    write_delimited(whole, {"mx": joined[:, 0], "my": joined[:, 1], "mz": joined[:, 2]})
    status, out, _ = fit_json([whole], capsys)
    expected = json.loads(out)
    monkeypatch.setattr(stream, "BLOCK_BYTES", 64_000)  # several chunks of the big log
    monkeypatch.setattr(loading, "STREAM_BYTES", big.stat().st_size)  # streamed for the big log's size
    status_streamed, out_streamed, err = fit_json(logs, capsys)
    got = json.loads(out_streamed)
    assert status == status_streamed == 0 and err == ""
    assert got["streamed"] == {"rows": len(joined), "assessed_every": 1, "reader": "read_delimited"}
    # the same moments summed in another order and frame: ~1e-12 of the 200-count field
    assert np.allclose(got["hard_iron_offset"], expected["hard_iron_offset"], rtol=0, atol=1e-9)
    assert np.allclose(got["soft_iron_matrix"], expected["soft_iron_matrix"], rtol=1e-9)
    # and as the ordinary reader fits the three logs together (not streamed)
    monkeypatch.setattr(loading, "STREAM_BYTES", 1 << 62)
    _, out_together, _ = fit_json(logs, capsys)
    assert np.allclose(json.loads(out_together)["hard_iron_offset"], got["hard_iron_offset"], rtol=0, atol=1e-9)
