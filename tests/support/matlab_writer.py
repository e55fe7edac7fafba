"""MAT-files for the tests: v5 through scipy.io.savemat, and v7.3 as MATLAB writes it (an
HDF5 file behind a 512-byte userblock holding MATLAB's header text, every array stored
transposed, column-major, with its MATLAB_class attribute), so no one's data is needed."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: The 128-byte header MATLAB writes into a v7.3 file's userblock (text, subsystem offset, version, endian).
V73_HEADER = (
    b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Dec 24 05:00:00 2026 HDF5 schema 1.00 .".ljust(116)
    + bytes(8)
    + b"\x00\x02"
    + b"IM"
)


def write_v5(path, variables: Mapping[str, object]) -> None:
    """A v5 MAT-file (what MATLAB's save -v7 writes, uncompressed here)."""
    import scipy.io

    scipy.io.savemat(path, dict(variables))


def write_v73(path, variables: Mapping[str, object]) -> None:
    """A v7.3 MAT-file: numbers as double datasets (transposed, as MATLAB stores them), text as
    char (uint16), a dict as a struct group of its fields."""
    import h5py

    def put(group, name, value):
        if isinstance(value, Mapping):
            inner = group.create_group(name)
            inner.attrs["MATLAB_class"] = np.bytes_("struct")
            for field, item in value.items():
                put(inner, field, item)
        elif isinstance(value, str):
            data = np.array([[ord(c) for c in value]], dtype=np.uint16).T
            group.create_dataset(name, data=data).attrs["MATLAB_class"] = np.bytes_("char")
        else:
            array = np.atleast_2d(np.asarray(value, dtype=float))
            if np.asarray(value).ndim == 1:
                array = array.T  # MATLAB saves a vector from a column: N×1
            group.create_dataset(name, data=array.T).attrs["MATLAB_class"] = np.bytes_("double")

    with h5py.File(path, "w", userblock_size=512) as handle:
        for name, value in variables.items():
            put(handle, name, value)
    with open(path, "r+b") as stream:
        stream.write(V73_HEADER.ljust(512, b"\x00"))
