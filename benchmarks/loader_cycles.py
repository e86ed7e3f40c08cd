"""Memory over many load-instantiate-free-unload cycles of one FMU in one process (issue 20, "Unloading").

    python benchmarks/loader_cycles.py [--cycles 100] [--steps 10]

A host such as the FMI Compliance Checker dlcloses an FMU's library after use.  tests/fmus/c_host/cycles.c
does that ``--cycles`` times in one process (dlopen, instantiate, initialize, ``--steps`` steps of 0.01 s,
terminate, free, dlclose) and prints its resident memory after each cycle.  Rows: the plant FMU with the
project's library (harness/loader/loader.c; FMI 2.0 and 3.0, normal; FMI 2.0 standalone), each under
``env -i``.  Printed: RSS
after cycle 1 and the last, the growth and the growth per cycle.
"""
import argparse
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=100)
    ap.add_argument("--steps", type=int, default=10)
    args = ap.parse_args(argv)
    import shutil
    import subprocess

    from harness import fmuloader
    from harness.fmubuild import build
    from tests.fmus.test_loader import C_HOST_DIR, run_cycles
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="auvbf_cycles_"))
    exe = tmp / "cycles"
    subprocess.run([shutil.which("gcc"), "-std=c99", "-O2", f"-I{fmuloader._headers()}", str(C_HOST_DIR / "cycles.c"),
                    "-ldl", "-o", str(exe)], check=True)
    cases = []
    for fmi, kind in ((2, "normal"), (3, "normal"), (2, "standalone")):
        with fmuloader.standalone(kind == "standalone"):
            cases.append((f"loader.c, FMI {fmi}.0, {kind}, env -i", build("plant", tmp / f"{fmi}{kind}", fmi), fmi,
                          {}))
    print(f"{args.cycles} cycles of {args.steps} steps, plant FMU; RSS in KiB")
    print(f"{'case':46s} {'cycle 1':>8s} {'last':>8s} {'growth':>8s} {'per cycle':>9s}")
    for i, (name, fmu, fmi, env) in enumerate(cases):
        rss = run_cycles(exe, fmu, tmp / f"u{i}", fmi, args.cycles, args.steps, env=env)
        g = rss[-1] - rss[0]
        print(f"{name:46s} {rss[0]:8d} {rss[-1]:8d} {g:8d} {g / (len(rss) - 1):9.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
