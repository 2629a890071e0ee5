#!/usr/bin/env python3
"""Runs per second of one 40-run sweep: on N local worker processes and on a Dask LocalCluster.

Usage::

    python scripts/sweep_throughput.py                     # 2 local workers, then Dask (2 workers)
    python scripts/sweep_throughput.py --label after --json sweep-after.json
    python scripts/sweep_throughput.py --repeats 2 --duration 8

The grid: 40 runs, whitcomb, berghuis, compensator3, canudas_nonlinear, computed_torque ×
thesis_2dof_vertical, ur5 × velocity noise 0, 0.01, 0.02, 0.05 rad/s, θ̂(0) = 0, seed 0,
``--duration`` s per run (each law's own step). Each measurement is one
``thesis-ctl sweep`` (in this process, through :func:`thesis_ctl.cli.main`) into a fresh
temporary folder, so nothing is resumed; runs/s = runs ÷ the sweep's wall time. The Dask
cluster (``LocalCluster``: processes, one thread each, loopback only, BLAS pinned to one thread
as for local workers) is started before and closed after its sweep; its start-up time is
reported apart. Σ run wall s is the sum of the runs' own wall times (the table's
``wall_time``): against wall × workers it tells run time from scheduling and start-up
overhead. The load average (1 min) is read before and after each measurement: on a
shared machine, compare numbers taken at a similar load.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

GRID = [
    "--controllers", "whitcomb,berghuis,compensator3,canudas_nonlinear,computed_torque",
    "--robots", "thesis_2dof_vertical,ur5",
    "--velocity-noise", "0,0.01,0.02,0.05",
    "--theta0", "zero",
    "--seeds", "0",
]  # fmt: skip


def _sweep(extra: list[str], duration: float) -> tuple[float, dict, float]:
    """One sweep into a fresh folder; (wall s, the sweep's JSON summary, the sum of the runs'
    own wall times from its table)."""
    from thesis_ctl.cli import main

    with tempfile.TemporaryDirectory(prefix="sweep-throughput-") as tmp:
        argv = [
            "sweep", *GRID, "--duration", f"{duration:g}", "--out", str(Path(tmp) / "out"),
            "--no-plot", "--json", *extra,
        ]  # fmt: skip
        buf = io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(buf):
            rc = main(argv)
        wall = time.perf_counter() - t0
        with open(Path(tmp) / "out" / "results.csv", newline="", encoding="utf-8") as f:
            busy = sum(float(row["wall_time"] or 0.0) for row in csv.DictReader(f))
    summary = json.loads(buf.getvalue().strip().splitlines()[-1])
    if rc not in (0, 3):  # 3: a run diverged (a row of the table, still a run done)
        raise SystemExit(f"sweep failed with exit code {rc}: {summary}")
    return wall, summary, busy


def measure(mode: str, workers: int, duration: float) -> dict:
    load0 = os.getloadavg()[0]
    startup = None
    if mode == "local":
        wall, summary, busy = _sweep(["--workers", str(workers)], duration)
    else:
        from distributed import LocalCluster

        from thesis_ctl.experiments import pinned_threads

        t0 = time.perf_counter()
        with (
            pinned_threads(),
            LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                scheduler_port=0,
                dashboard_address=None,
            ) as cluster,
        ):
            startup = time.perf_counter() - t0
            wall, summary, busy = _sweep(["--scheduler", cluster.scheduler_address], duration)
    runs = int(summary["ran"])
    return {
        "mode": mode,
        "workers": workers,
        "runs": runs,
        "status": summary["status"],
        "wall_s": wall,
        "runs_per_s": runs / wall,
        "sum_run_wall_s": busy,
        "cluster_startup_s": startup,
        "load_before": load0,
        "load_after": os.getloadavg()[0],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2, help="local / Dask workers (default 2)")
    p.add_argument("--duration", type=float, default=8.0, help="s per run (default 8)")
    p.add_argument("--repeats", type=int, default=1, help="alternate local/Dask this many times")
    p.add_argument("--modes", default="local,dask", help="comma list of local, dask")
    p.add_argument("--label", default="", help="a tag printed in the table (e.g. before)")
    p.add_argument("--json", metavar="OUT", help="also write the measurements here")
    args = p.parse_args(argv)
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    rows = []
    for rep in range(args.repeats):
        for mode in modes:
            r = measure(mode, args.workers, args.duration)
            r["repeat"] = rep + 1
            r["label"] = args.label
            rows.append(r)
            print(
                f"{mode}: {r['runs']} runs in {r['wall_s']:.1f} s = {r['runs_per_s']:.2f} runs/s"
                + (
                    f" (cluster start-up {r['cluster_startup_s']:.1f} s, not counted)"
                    if r["cluster_startup_s"] is not None
                    else ""
                )
                + f"; load {r['load_before']:.2f} → {r['load_after']:.2f}",
                file=sys.stderr,
            )
    print(
        "| tree | repeat | scheduler | workers | runs | wall s | runs/s "
        "| Σ run wall s | load avg (1 min) |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        sched = "local processes" if r["mode"] == "local" else "Dask LocalCluster"
        print(
            f"| {r['label'] or '—'} | {r['repeat']} | {sched} | {r['workers']} | {r['runs']} "
            f"| {r['wall_s']:.1f} | {r['runs_per_s']:.2f} | {r['sum_run_wall_s']:.1f} "
            f"| {r['load_before']:.2f} → {r['load_after']:.2f} |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
