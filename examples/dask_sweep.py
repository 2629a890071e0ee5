"""A sweep on a Dask cluster, with its summary plot.

Starts a Dask LocalCluster on this machine (loopback only), points ``thesis-ctl sweep
--scheduler`` at it, and writes the sweep's table (``results.csv``, one row per run) and its summary
plot (``summary.png``) to ``--out``:

    python examples/dask_sweep.py --out sweep-dask              # 2 laws × 3 noise levels × 2 seeds
    python examples/dask_sweep.py --out /tmp/s --duration 0.2

On a real cluster, start ``dask scheduler`` and ``dask worker`` yourself and pass its address:
``thesis-ctl sweep --scheduler tcp://HOST:8786 ...``. Needs the sweep extra
(``pip install -e ".[sweep]"``: dask[distributed]).
"""

from __future__ import annotations

import argparse
import sys

from distributed import LocalCluster

from thesis_ctl.cli import main as thesis_ctl


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="sweep-dask", help="output folder (default sweep-dask)")
    p.add_argument("--duration", type=float, default=2.0, help="seconds per run (default 2)")
    p.add_argument("--workers", type=int, default=2, help="Dask worker processes (default 2)")
    args = p.parse_args(argv)
    with LocalCluster(
        n_workers=args.workers,
        threads_per_worker=1,
        host="127.0.0.1",  # loopback: nothing listens beyond this machine
        scheduler_port=0,
        dashboard_address=None,
    ) as cluster:
        print(f"Dask scheduler at {cluster.scheduler_address}")
        rc = thesis_ctl(
            [
                "sweep",
                "--scheduler", cluster.scheduler_address,
                "--controllers", "berghuis,whitcomb",
                "--robots", "thesis_2dof_vertical",
                "--velocity-noise", "0,0.02,0.05",
                "--seeds", "0,1",
                "--duration", str(args.duration),
                "--out", args.out,
            ]
        )  # fmt: skip
    print(f"table and summary plot in {args.out}/")
    return rc


if __name__ == "__main__":
    sys.exit(main())
