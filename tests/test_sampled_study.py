"""The sampled-data study (thesis_ctl.sampled_study) as a section of the reproduction report and
as ``thesis-ctl compare --sampling-study``: its numbers against direct ``simulate`` calls."""

from __future__ import annotations

import json

import numpy as np
import pytest

from thesis_ctl import load_robot, simulate
from thesis_ctl.cli import main
from thesis_ctl.controllers import make
from thesis_ctl.metrics import thesis_metrics
from thesis_ctl.trajectories import thesis_reference

ARM = "thesis_2dof_vertical"
LAWS = ("computed_torque", "observer_tracking")
#: Plant steps, worked by hand: each law's safe step on this arm (1 ms; 0.62 ms for
#: observer_tracking), or the largest below it that divides Ts.
DT = {
    ("computed_torque", None): 1e-3,
    ("computed_torque", 2000.0): 5e-4,
    ("computed_torque", 1000.0): 1e-3,
    ("observer_tracking", None): 6.2e-4,
    ("observer_tracking", 2000.0): 5e-4,
    ("observer_tracking", 1000.0): 5e-4,
}


@pytest.fixture(scope="module")
def plant():
    return load_robot(ARM)


def _check_row(plant, row: dict, duration: float) -> None:
    """The row's numbers are those of a direct simulate() with the same control period."""
    law, rate = row["law"], row["rate"]
    dt = DT[(law, rate)]
    assert row["dt"] == pytest.approx(dt, rel=1e-12)
    assert row["duration"] == duration
    Ts = None if rate is None else 1.0 / rate
    res = simulate(
        plant,
        make(law, plant.copy()),
        thesis_reference("IJ"),
        duration=duration,
        dt=dt,
        control_period=Ts,
        raise_on_divergence=False,
    )
    m = thesis_metrics(res)
    assert row["e_pct"] == pytest.approx(max(m["tracking_error_pct"]), rel=1e-12)
    assert row["rms_e"] == pytest.approx(max(m["rms_tracking_error"]), rel=1e-12)
    if law == "observer_tracking":
        x1t = res.state("x1_hat") - res.q
        assert row["rms_x1_tilde"] == pytest.approx(np.sqrt((x1t**2).mean(axis=0)).max(), rel=1e-12)
    else:
        assert row["rms_x1_tilde"] is None
    # chattering: τ at every sample (every m-th recorded step), RMS of Δτ/Ts, worst joint
    period = dt if Ts is None else Ts
    step = round(period / dt)
    tau_k = res.tau[::step]
    d = np.diff(tau_k, axis=0) / period
    assert row["chattering"] == pytest.approx(np.sqrt((d**2).mean(axis=0)).max(), rel=1e-9)
    if res.divergence is None:
        assert row["status"] == "ok" and row["diverged_at"] is None
    else:
        assert row["status"] == "diverged"
        assert row["diverged_at"] == pytest.approx(res.divergence.t, abs=1e-12)


def test_compare_sampling_study_matches_direct_runs(plant, tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(
        [
            "compare", "--robot", ARM, "--trajectory", "IJ", "--controllers", ",".join(LAWS),
            "--sampling-study", "1000,2000", "--duration", "0.05", "--workers", "1",
            "--json", "--out", str(out),
        ]
    )  # fmt: skip
    rows = json.loads(capsys.readouterr().out)
    # observer_tracking diverges at 2 and 1 kHz (t = 0.038 and 0.0115 s,
    # docs/sampled-data.md): the study's finding, so the exit code stays 0
    assert code == 0
    assert [(r["law"], r["rate"]) for r in rows] == [
        (law, rate) for law in LAWS for rate in (None, 2000.0, 1000.0)
    ]
    assert {(r["law"], r["rate"]) for r in rows if r["status"] == "diverged"} == {
        ("observer_tracking", 2000.0),
        ("observer_tracking", 1000.0),
    }
    for row in rows:
        _check_row(plant, row, 0.05)
    assert json.loads((out / "compare.json").read_text()) == rows
    md = (out / "sampled-study.md").read_text()
    assert "| observer_tracking | 1000 | 0.0005 |" in md and "at 0.0115 s" in md
    assert (out / "sampled-study.png").stat().st_size > 10_000


def test_compare_sampling_study_exit_codes(capsys):
    base = ["compare", "--robot", ARM, "--trajectory", "IJ", "--duration", "0.05"]
    # a continuous run that diverges (a 5 ms step, 8 × the law's safe one) is not expected: 3
    code = main(
        [*base, "--controllers", "observer_tracking", "--sampling-study", "200", "--dt",
         "0.005", "--json", "--workers", "1"]
    )  # fmt: skip
    rows = json.loads(capsys.readouterr().out)
    assert code == 3 and rows[0]["rate"] is None and rows[0]["status"] == "diverged"
    for bad in (
        ["--sampling-study", "0"],
        ["--sampling-study", ","],
        ["--sampling-study", "1000", "--control-rate", "1000"],
        ["--sampling-study", "1000", "--dt", "0.0003"],
    ):
        assert main([*base, "--controllers", "computed_torque", *bad]) == 2
        assert "error:" in capsys.readouterr().err
    assert main([*base]) == 2  # no --controllers and no study
    assert "--controllers is required" in capsys.readouterr().err


def test_reproduce_section_matches_direct_runs(plant, tmp_path):
    from thesis_ctl.reproduce import reproduce
    from thesis_ctl.sampled_study import REPORT_DURATION

    out = tmp_path / "repro"
    scale = 0.05
    reproduce(
        ["II"],
        out=out,
        duration_scale=scale,
        workers=1,
        check_step=False,
        figures=False,
        sampled=True,
        sampled_laws=list(LAWS),
    )
    duration = REPORT_DURATION * scale
    rows = json.loads((out / "reproduction.json").read_text())["sampled_study"]
    assert [(r["law"], r["rate"]) for r in rows] == [
        (law, rate) for law in LAWS for rate in (None, 5000.0, 2000.0, 1000.0, 500.0)
    ]
    for row in rows:
        if (row["law"], row["rate"]) in DT:
            _check_row(plant, row, duration)
    text = (out / "reproduction.md").read_text()
    section = text.split("## Study: the laws under sampling")[1]
    assert f"{duration:g} s" in section
    assert "| observer_tracking | 1000 | 0.0005 |" in section and "at 0.0115 s" in section
    assert "not expected" not in section  # every divergence is at a sampled rate
    assert (out / "figures" / "study-sampled.png").is_file()
