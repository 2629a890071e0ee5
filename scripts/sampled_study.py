#!/usr/bin/env python3
"""The thesis's laws under sampling (see :mod:`thesis_ctl.sampled_study`).

The same study runs as a section of ``thesis-ctl reproduce`` (0.5 s) and as ``thesis-ctl compare
--sampling-study 5000,2000,1000,500`` (with compare's options).

Usage: python scripts/sampled_study.py [--out DIR] [--duration S] [--rates 5000,2000,1000,500]
       [--laws ID,ID] [--robot SRC] [--trajectory SPEC] [--workers N]
"""

from __future__ import annotations

import argparse
import sys

from thesis_ctl.sampled_study import RATES, sampled_study, write_report


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="sampled-study", help="output folder (default %(default)s)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated time, s (default 2)")
    p.add_argument("--rates", default=",".join(f"{r:g}" for r in RATES), help="Hz, comma list")
    p.add_argument("--laws", default=None, help="law ids (default: every law)")
    p.add_argument("--robot", default="thesis_2dof_vertical")
    p.add_argument("--trajectory", default="IJ")
    p.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    args = p.parse_args(argv)
    rates = [float(x) for x in args.rates.split(",") if x.strip()]
    laws = None if args.laws is None else [x.strip() for x in args.laws.split(",") if x.strip()]
    rows = sampled_study(
        laws,
        robot=args.robot,
        trajectory=args.trajectory,
        rates=rates,
        duration=args.duration,
        workers=args.workers,
    )
    command = "python scripts/sampled_study.py " + " ".join(sys.argv[1:] if argv is None else argv)
    md, png = write_report(rows, args.out, command=command.strip())
    diverged = sum(r["diverged_at"] is not None for r in rows)
    print(f"{len(rows)} runs ({diverged} diverged); wrote {md} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
