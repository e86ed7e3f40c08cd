"""Sizes and build times of the FMUs with the project's loader, normal and standalone (issue 20).

    python benchmarks/loader_sizes.py [--out DIR]

Builds the plant and the adaptive controller for FMI 2.0 and 3.0, each as ``auvbf build`` does (normal:
the loader and pythonfmu's library) and as ``auvbf build --standalone`` does (plus libpython and the
zipped standard-library modules the FMU imports), timing each build, and prints one row per FMU: its
size, the size of its interpreter's parts (libpython, the module zip, the extension modules) and the
build time.  Build times depend on the machine's load (2 shared cores here): the sizes do not.
"""
import argparse
import io
import pathlib
import sys
import tempfile
import time
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def parts(fmu):
    """(libpython, module zip, extension modules, number of zipped modules) in bytes, uncompressed; zeros if none."""
    lib = zipped = ext = n = 0
    with zipfile.ZipFile(fmu) as z:
        for i in z.infolist():
            if "/python/lib/" not in i.filename:
                continue
            if i.filename.endswith(".zip"):
                zipped = i.file_size
                n = len(zipfile.ZipFile(io.BytesIO(z.read(i.filename))).namelist())
            elif "/lib-dynload/" in i.filename:
                ext += i.file_size
            else:
                lib = i.file_size
    return lib, zipped, ext, n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=None, help="folder for the FMUs (default: a temporary folder)")
    args = ap.parse_args(argv)
    from harness import fmuloader
    from harness.fmubuild import build
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix="auvbf_sizes_"))
    print(f"{'FMU':36s} {'FMI':>3s} {'kind':>10s} {'size MB':>8s} {'libpython':>9s} {'zip MB':>6s} "
          f"{'modules':>7s} {'ext MB':>6s} {'build s':>7s}")
    for fmi in (2, 3):
        for kind in ("normal", "standalone"):
            d = out / f"fmi{fmi}-{kind}"
            for what in ("plant", "controller"):
                t0 = time.perf_counter()
                with fmuloader.standalone(kind == "standalone"):
                    f = build(what, d, fmi)
                dt = time.perf_counter() - t0
                lib, zipped, ext, n = parts(f)
                print(f"{f.name:36s} {fmi:3d} {kind:>10s} {f.stat().st_size / 1e6:8.2f} {lib / 1e6:9.2f} "
                      f"{zipped / 1e6:6.2f} {n:7d} {ext / 1e6:6.2f} {dt:7.1f}")
    print(f"FMUs in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
