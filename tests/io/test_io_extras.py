"""Heavy readers are optional: without their package the error names the pip command."""

from __future__ import annotations

import importlib

import pytest

import rumbo._optional
from rumbo.cli import main

CASES = [
    ("flight.ulg", b"ULog\x01\x12\x35\x01" + bytes(8), "pyulog", "ulog"),
    ("flight.bin", b"\xa3\x95\x80" + bytes(86), "pymavlink", "dataflash"),
    ("bag.mcap", b"\x89MCAP0\r\n", "rosbags", "ros"),
    ("trial.hdf5", b"\x89HDF\r\n\x1a\n", "h5py", "hdf5"),
]


@pytest.mark.parametrize(("name", "content", "package", "extra"), CASES)
def test_missing_extra_names_the_install_command(tmp_path, monkeypatch, capsys, name, content, package, extra):
    real = importlib.import_module

    def without(module, *args):
        if module.split(".")[0] == package:
            raise ImportError(f"No module named {module!r}")
        return real(module, *args)

    monkeypatch.setattr(rumbo._optional.importlib, "import_module", without)
    path = tmp_path / name
    path.write_bytes(content)
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"needs the {package} package; install it with: pip install 'rumbo[{extra}]'" in err


def test_missing_pyserial(tmp_path, monkeypatch, capsys):
    real = importlib.import_module
    monkeypatch.setattr(
        rumbo._optional.importlib,
        "import_module",
        lambda module, *a: (_ for _ in ()).throw(ImportError()) if module == "serial" else real(module, *a),
    )
    assert main(["record", "--port", "/dev/null", "-o", str(tmp_path / "s.csv")]) == 2
    assert "pip install 'rumbo[serial]'" in capsys.readouterr().err
    assert not (tmp_path / "s.csv").exists()
