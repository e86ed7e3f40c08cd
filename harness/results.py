"""Result files written so that a reader never sees a half-written file.

Every file is written to a temporary file in the same folder and renamed into
place (``os.replace`` is atomic on POSIX and Windows).
"""
import io
import json
import os
import pathlib
import tempfile

import numpy as np

__all__ = ["write_csv", "write_json", "read_csv", "atomic_write_bytes"]


def atomic_write_bytes(path, data):
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def write_csv(path, columns, names=None):
    """Write a table of equal-length columns as CSV with a header (17 significant digits)."""
    names = list(names or columns)
    n = len(columns[names[0]]) if names else 0
    arr = np.column_stack([np.asarray(columns[k], dtype=float) for k in names]) if n else np.zeros((0, len(names)))
    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    if n:
        np.savetxt(buf, arr, delimiter=",", fmt="%.17g")
    return atomic_write_bytes(path, buf.getvalue().encode("utf-8"))


def read_csv(path):
    """Read a CSV written by :func:`write_csv` into ``{name: array}``."""
    path = pathlib.Path(path)
    with open(path, encoding="utf-8") as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return {k: np.zeros(0) for k in names}
    return {k: data[:, i] for i, k in enumerate(names)}


def write_json(path, obj):
    """Write JSON (sorted keys, indented) atomically."""
    return atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode("utf-8"))
