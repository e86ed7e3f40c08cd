#!/usr/bin/env python3
"""Build dist/AUVPlant.fmu and dist/BottomFollowingController.fmu (same as ``auvbf build``)."""
import argparse
import sys

from harness import fmuloader
from harness.fmubuild import build_all


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="dist", help="output folder (default: dist)")
    ap.add_argument("--standalone", action="store_true", help="the FMUs carry their interpreter (auvbf build "
                    "--standalone)")
    args = ap.parse_args(argv)
    with fmuloader.standalone(args.standalone):
        for p in build_all(args.out):
            print(f"built {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
