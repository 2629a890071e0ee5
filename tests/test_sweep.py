"""The sweep engine: grid expansion, failures as rows, resume, local processes and Dask.

Every sweep here is a few runs of 0.05 s on the thesis's 2-DOF arm; the Dask test starts a
LocalCluster on 127.0.0.1 (threads, one worker), with timeouts, and always closes it.
No timing is asserted.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from thesis_ctl import ConfigError
from thesis_ctl.cli import main
from thesis_ctl.controllers import REGISTRY, Controller
from thesis_ctl.errors import UnknownNameError
from thesis_ctl.experiments import run_one
from thesis_ctl.sweep import ROWS_FILE, load_grid, read_rows, row_of, run_sweep

ARM = "thesis_2dof_vertical"


def small_grid(**kw):
    values = dict(
        controllers=["computed_torque", "berghuis"],
        robots=[ARM],
        velocity_noise=[0.0, 0.02],
        theta0=["zero", "half"],
        seeds=[0, 1],
        duration=0.05,
    )
    values.update(kw)
    return load_grid(overrides=values)


def test_grid_expands_and_collapses_theta0_for_laws_without_an_estimate():
    runs = small_grid().runs()
    ct = [r for r in runs if r.law == "computed_torque"]
    bg = [r for r in runs if r.law == "berghuis"]
    assert len(ct) == 2 * 2 and {r.theta0 for r in ct} == {"none"}
    assert len(bg) == 2 * 2 * 2 and {r.theta0 for r in bg} == {"zero", "half"}
    assert len({r.key for r in runs}) == len(runs)


def test_grid_from_toml_with_flag_overrides(tmp_path):
    cfg = tmp_path / "grid.toml"
    cfg.write_text(
        'controllers = ["whitcomb"]\nrobots = ["thesis_2dof_vertical"]\n'
        "velocity_noise = [0.0, 0.01, 0.05]\nseeds = [0, 1, 2]\nduration = 0.5\n"
    )
    grid = load_grid(cfg, {"seeds": [7], "duration": None})
    assert grid.controllers == ["whitcomb"] and grid.seeds == [7] and grid.duration == 0.5
    assert grid.velocity_noise == [0.0, 0.01, 0.05]
    bad = tmp_path / "bad.toml"
    bad.write_text('controlers = ["whitcomb"]\n')
    with pytest.raises(ConfigError, match="unknown keys"):
        load_grid(bad)


@pytest.mark.parametrize(
    ("overrides", "error", "match"),
    [
        ({"controllers": ["berghus"]}, UnknownNameError, "did you mean 'berghuis'"),
        ({"robots": ["no_such_arm"]}, UnknownNameError, "unknown robot"),
        ({"velocity_noise": [-1.0]}, ConfigError, "velocity noise"),
        ({"theta0": ["quarter"]}, ConfigError, "theta0"),
        ({"dt": 1.0}, ConfigError, "dt must be"),
    ],
)
def test_bad_grid_fails_before_any_run(overrides, error, match):
    with pytest.raises(error, match=match):
        small_grid(**overrides)


def test_cli_reports_an_unknown_law_in_one_line(tmp_path, capsys):
    rc = main(["sweep", "--controllers", "berghus", "--robots", ARM, "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("thesis-ctl: error: unknown controller")
    assert not (tmp_path / ROWS_FILE).exists()


class _Boom(Controller):
    id = "test_boom"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        if t > 0.02:
            raise RuntimeError("boom at t > 0.02")
        return np.zeros(self.n), np.zeros(0)


def test_failed_and_diverged_runs_are_rows_not_crashes(tmp_path, monkeypatch):
    monkeypatch.setitem(REGISTRY, "test_boom", _Boom)
    grid = load_grid(
        overrides=dict(
            controllers=["test_boom", "computed_torque"],
            robots=[ARM],
            velocity_noise=[0.0, 1e4],  # σ = 10⁴ rad/s: computed torque drives |q̇| past limits
            duration=0.05,
        )
    )
    summary = run_sweep(grid, tmp_path, workers=1, progress=False, plot=False)
    df = pd.read_csv(summary["table"])
    assert len(df) == 4
    boom = df[df.controller == "test_boom"]
    assert set(boom.status) == {"error"}
    assert boom.error.str.contains("RuntimeError: boom").all()
    ct = df[df.controller == "computed_torque"].set_index("velocity_noise")
    assert ct.loc[0.0, "status"] == "ok" and ct.loc[0.0, "max_tracking_error_pct"] < 1e-6
    assert ct.loc[1e4, "status"] == "diverged" and ct.loc[1e4, "error"]
    assert np.isfinite(ct.loc[1e4, "diverged_at"])


def test_rerun_skips_finished_rows_and_recovers_from_a_torn_line(tmp_path):
    grid = small_grid(controllers=["computed_torque"], theta0=["zero"])
    first = run_sweep(grid, tmp_path, workers=1, progress=False, plot=False)
    assert first["ran"] == 4 and first["skipped"] == 0
    log = tmp_path / ROWS_FILE
    lines = log.read_text().splitlines()
    # an interruption: the last two rows lost, one of them half-written
    log.write_text("\n".join(lines[:2]) + "\n" + lines[2][: len(lines[2]) // 2])
    second = run_sweep(grid, tmp_path, workers=1, progress=False, plot=False)
    assert second["ran"] == 2 and second["skipped"] == 2
    rows = read_rows(tmp_path)
    assert sorted(r["key"] for r in rows) == sorted(r.key for r in grid.runs())
    again = run_sweep(grid, tmp_path, workers=1, progress=False, plot=False)
    assert again["ran"] == 0
    df = pd.read_csv(again["table"])
    assert len(df) == 4 and set(df.status) == {"ok"}


def test_parallel_local_sweep_matches_serial_runs(tmp_path):
    grid = small_grid(controllers=["berghuis"], theta0=["half"], velocity_noise=[0.02])
    summary = run_sweep(grid, tmp_path / "par", workers=2, progress=False)
    assert summary["status"] == {"ok": 2}
    assert (tmp_path / "par" / "summary.png").stat().st_size > 0
    grid_json = json.loads((tmp_path / "par" / "grid.json").read_text())
    assert grid_json["controllers"] == ["berghuis"]
    df = pd.read_csv(summary["table"]).set_index("seed")
    for spec in grid.runs():
        row = row_of(run_one(spec))  # in this process
        assert row["status"] == "ok"
        np.testing.assert_array_equal(
            row["metrics"]["tracking_error_pct"],
            [df.loc[spec.seed, "tracking_error_pct_1"], df.loc[spec.seed, "tracking_error_pct_2"]],
        )


def test_parquet_table(tmp_path):
    pytest.importorskip("pyarrow")
    grid = small_grid(controllers=["computed_torque"], velocity_noise=[0.0], seeds=[0])
    summary = run_sweep(grid, tmp_path, workers=1, fmt="parquet", progress=False, plot=False)
    assert pd.read_parquet(summary["table"]).status.tolist() == ["ok"]


def test_sweep_on_a_dask_local_cluster(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
        timeout=30,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        rc = main(
            [
                "sweep",
                "--controllers",
                "computed_torque,berghuis",
                "--robots",
                ARM,
                "--velocity-noise",
                "0,0.02",
                "--theta0",
                "half",
                "--duration",
                "0.05",
                "--scheduler",
                address,
                "--out",
                str(tmp_path),
                "--json",
            ]
        )
        assert rc == 0
        summary = json.loads(capsys.readouterr().out)
    assert summary["ran"] == 4 and summary["status"] == {"ok": 4}
    df = pd.read_csv(summary["table"])
    local = run_one(
        next(
            s
            for s in small_grid().runs()
            if s.law == "berghuis"
            and s.velocity_noise == 0.02
            and s.theta0 == "half"
            and s.seed == 0
        )
    )
    got = df[(df.controller == "berghuis") & (df.velocity_noise == 0.02)].iloc[0]
    assert got.tracking_error_pct_1 == local.metrics["tracking_error_pct"][0]


def test_unreachable_scheduler_is_a_config_error(tmp_path):
    pytest.importorskip("distributed")
    grid = small_grid(controllers=["computed_torque"], velocity_noise=[0.0], seeds=[0])
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler"):
        run_sweep(
            grid, tmp_path, scheduler="tcp://127.0.0.1:9", progress=False, scheduler_timeout=2
        )


# ----------------------------------------------------------------------------- SIGKILL
def _thesis_ctl():
    import os
    import shutil
    import sys

    return shutil.which("thesis-ctl") or os.path.join(os.path.dirname(sys.executable), "thesis-ctl")


def kill_when(argv, ready, timeout=120.0):
    """Start ``argv`` in its own process group; SIGKILL the group as soon as ``ready()``.

    Returns True if it was killed while still running (False: it finished first).
    """
    import os
    import signal
    import subprocess
    import time

    proc = subprocess.Popen(
        argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end and proc.poll() is None and not ready():
            time.sleep(0.005)
        running = proc.poll() is None
        if running:
            os.killpg(proc.pid, signal.SIGKILL)
        return running
    finally:
        proc.wait(timeout=60)


def no_temporaries(folder):
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")] == []


def test_a_sweep_killed_mid_run_resumes_to_the_uninterrupted_table(tmp_path):
    argv = [
        _thesis_ctl(), "sweep", "--robots", ARM, "--controllers", "computed_torque,berghuis",
        "--velocity-noise", "0.01", "--seeds", ",".join(map(str, range(8))),
        "--duration", "0.5", "--workers", "1", "--no-plot",
    ]  # fmt: skip
    killed = tmp_path / "killed"
    log = killed / ROWS_FILE

    def two_rows():
        return log.exists() and log.read_bytes().count(b"\n") >= 2

    assert kill_when([*argv, "--out", str(killed)], two_rows), "finished before the kill"
    before = log.read_bytes()
    finished = before[: before.rfind(b"\n") + 1]
    assert 2 <= finished.count(b"\n") < 16 and not (killed / "results.csv").exists()
    import subprocess

    subprocess.run([*argv, "--out", str(killed)], check=True, capture_output=True, timeout=300)
    after = log.read_bytes()
    assert after.startswith(finished)  # the finished runs were kept, not redone
    assert after.count(b"\n") == 16 and after.endswith(b"\n")
    assert len(read_rows(killed)) == 16 and no_temporaries(killed)
    subprocess.run([*argv, "--out", str(tmp_path / "whole")], check=True, timeout=300)
    a = pd.read_csv(killed / "results.csv").drop(columns="wall_time")
    b = pd.read_csv(tmp_path / "whole" / "results.csv").drop(columns="wall_time")
    pd.testing.assert_frame_equal(a, b)


# ----------------------------------------------------------------------------- the run pipeline
def test_run_spec_round_trips_through_json():
    from thesis_ctl.experiments import RunSpec

    spec = RunSpec(
        key="k", robot="ur5", law="mod:Law", trajectory=None, duration=1.0, dt=None,
        gains={"K1": [1.0, 2.0]}, payload=(0.5, "tool0"), payload_step=(1.0, 2.0, "tool0"),
        lock_joints=(("wrist_3_joint", None), ("wrist_2_joint", 0.25)), keep_result=True,
    )  # fmt: skip
    assert RunSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec


def test_saved_runs_are_resumed_only_for_the_identical_spec(tmp_path):
    from dataclasses import replace

    from thesis_ctl.experiments import RunSpec, run_many

    spec = RunSpec(
        key="a/b", robot=ARM, law="berghuis", trajectory="IJ", duration=0.05, dt=1e-3,
        save=str(tmp_path), keep_result=True,
    )  # fmt: skip
    (first,) = run_many([spec], workers=1)
    assert first.status == "ok" and not first.resumed and first.result is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_b.json", "a_b.npz"]
    (again,) = run_many([spec], workers=1)
    assert again.resumed and again.metrics == first.metrics and again.wall_time == first.wall_time
    np.testing.assert_array_equal(again.result.q, first.result.q)  # read back from the file
    (changed,) = run_many([replace(spec, dt=5e-4)], workers=1)
    assert not changed.resumed and changed.dt == 5e-4
    (fresh,) = run_many([spec], workers=1, resume=False)
    assert not fresh.resumed
