"""Result files written so that a reader never sees a half-written file.

Every file is written to a temporary file in the same folder, flushed to disk
and renamed into place (``os.replace`` is atomic on POSIX and Windows): a
reader sees the old file or the new one, never a part; a write that fails
(disk full, Ctrl-C) leaves the old file and no temporary behind.  The file
gets the permissions an ordinary ``open(path, "w")`` would give it (the
temporary file of ``mkstemp`` is private, 0600).
"""
import io
import json
import os
import pathlib
import tempfile

import numpy as np

__all__ = ["write_csv", "write_json", "read_csv", "atomic_write_bytes"]


def _umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Mode of a newly written results file: 0666 less the process umask (read at import).
FILE_MODE = 0o666 & ~_umask()


def atomic_write_bytes(path, data):
    """Write ``data`` to ``path`` through a temporary file, fsync and a rename."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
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
        body = fh.read()
    if not body.strip():                      # header only: a run that kept no rows
        return {k: np.zeros(0) for k in names}
    data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    return {k: data[:, i] for i, k in enumerate(names)}


def write_json(path, obj):
    """Write JSON (sorted keys, indented) atomically."""
    return atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode("utf-8"))
