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
import math
import os
import pathlib
import tempfile

import numpy as np

__all__ = ["write_csv", "write_json", "read_csv", "atomic_write_bytes", "write_rows_csv", "read_rows_csv"]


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


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return str(v)


def rows_csv_metadata(title, columns):
    """What a table of runs is and what each column means, for the campaign's JSON beside the CSV
    (``columns``: ``(name, unit, description)``)."""
    return {"title": title, "columns": [{"name": n, "unit": u, "description": d} for n, u, d in columns]}


def write_rows_csv(path, title, columns, rows):
    """A table of runs (sweep.csv, roa.csv) as a plain CSV: the header first, one row per dict in ``rows``
    (None: empty), nothing else, so that every CSV reader (``pandas.read_csv`` without options, a
    spreadsheet) sees one row per run.  ``title`` and the column descriptions (``(name, unit,
    description)``) go in the campaign's JSON (:func:`rows_csv_metadata`)."""
    import csv
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([n for n, _, _ in columns])
    for r in rows:
        w.writerow([_cell(r.get(n)) for n, _, _ in columns])
    return atomic_write_bytes(path, buf.getvalue().encode("utf-8"))


def read_rows_csv(path, text=()):
    """The rows of :func:`write_rows_csv`'s file as dicts: the ``text`` columns as written, the others as
    floats (empty cells None; a cell that is not a number stays text).  Leading ``#`` lines (files written
    before the tables became plain CSV) are skipped."""
    import csv
    with open(path, encoding="utf-8") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    out = []
    for r in csv.DictReader(lines):
        row = {}
        for k, v in r.items():
            if k in text:
                row[k] = v
            elif v == "":
                row[k] = None
            else:
                try:
                    row[k] = float(v)
                except ValueError:
                    row[k] = v
        out.append(row)
    return out

