"""Reproduction of Tables II–IX (smoke runs), the studies, and `thesis-ctl compare`."""

from __future__ import annotations

import csv
import json

import pytest

from thesis_ctl.cli import main
from thesis_ctl.controllers import REGISTRY
from thesis_ctl.experiments import RunOutcome, RunSpec, run_many, run_one
from thesis_ctl.loading import bundled_robots
from thesis_ctl.reproduce import (
    DT,
    DURATION,
    METRIC_NAMES,
    TableResult,
    _claim_verdicts,
    band_spec,
    reproduce,
    run_problems,
)
from thesis_ctl.thesis_tables import TABLES, Claim


def test_printed_tables_are_consistent():
    """Every run names a registered law and a bundled arm, has one value per joint, and every
    claim refers to runs that exist."""
    arms = bundled_robots()
    shapes = {"II": 3}
    for t, spec in TABLES.items():
        assert set(DURATION) >= {t} and set(DT) >= {t}
        keys = {r.key for r in spec.runs}
        for run in spec.runs:
            assert run.law in REGISTRY, run.law
            assert run.robot in arms
            for metric, vals in run.printed.items():
                assert len(vals) == shapes.get(t, 2), (t, run.key, metric)
        for claim in spec.claims:
            other = TABLES[claim.worse_table] if claim.worse_table else spec
            assert claim.better in keys
            assert claim.worse in {r.key for r in other.runs}
            assert claim.metric in next(r for r in spec.runs if r.key == claim.better).printed


def _outcome(key, metrics):
    spec = RunSpec(
        key=key,
        robot="thesis_2dof_vertical",
        law="berghuis",
        trajectory="IJ",
        duration=1.0,
        dt=1e-3,
    )
    return RunOutcome(spec, "ok", metrics)


def test_claim_verdicts_compare_the_right_numbers():
    spec = TABLES["V"]
    res = TableResult(
        spec,
        1.0,
        1e-3,
        {
            "canudas": _outcome("c", {"tracking_error_pct": [2.0, 1.0]}),
            "proposed": _outcome("p", {"tracking_error_pct": [1.0, 3.0]}),
        },
        {},
    )
    c0 = Claim("x", "tracking_error_pct", "proposed", "canudas", 0)
    c1 = Claim("x", "tracking_error_pct", "proposed", "canudas", 1)
    pv, mv, pb, pw, mb, mw = _claim_verdicts(c0, res, {"V": res})
    assert (pv, mv, pb, pw, mb, mw) == ("yes", "yes", 4.2, 5.6, 1.0, 2.0)
    assert _claim_verdicts(c1, res, {"V": res})[1] == "no"


def test_smoke_reproduction_of_every_table_with_studies(tmp_path):
    """A short version of every run behind Tables II–IX (and of the studies): the report,
    CSV, JSON and figures are written, each printed cell appears beside a measured number."""
    out = tmp_path / "repro"
    results = reproduce(out=out, duration_scale=0.02, workers=2, studies=True)
    assert set(results) == set(TABLES)
    text = (out / "reproduction.md").read_text()
    for t, spec in TABLES.items():
        assert f"## Table {t} — {spec.title}" in text
    assert "## Study: velocity noise" in text and "## Study: payload step" in text
    assert "## Study: the laws under sampling" in text
    rows = list(csv.DictReader((out / "reproduction.csv").open()))
    n_cells = sum(len(v) for spec in TABLES.values() for r in spec.runs for v in r.printed.values())
    assert len(rows) == n_cells
    assert all(row["measured"] not in ("", "None") for row in rows)
    data = json.loads((out / "reproduction.json").read_text())
    assert {c["measured_supports"] for c in data["claims"]} <= {"yes", "no", "n/a"}
    assert len(data["claims"]) == sum(len(s.claims) for s in TABLES.values())
    statuses = {r["status"] for r in data["runs"].values()}
    assert "error" not in statuses
    assert {r["status"] for r in data["sampled_study"]} <= {"ok", "diverged"}
    figs = {p.name for p in (out / "figures").glob("*.png")}
    assert {
        "tableIII-payload.png",
        "tableV-x2_tilde.png",
        "study-noise.png",
        "study-payload.png",
        "study-sampled.png",
    } <= figs
    # the measured numbers are those of the saved runs: recompute each from its result file
    from thesis_ctl.metrics import thesis_metrics
    from thesis_ctl.result import SimulationResult

    checked = 0
    for row in rows:
        if row["table"] != "IX" or row["law"] not in ("berghuis", "whitcomb"):
            continue
        path = data["runs"][f"IX-{row['run']}"]["result"]
        metrics = thesis_metrics(SimulationResult.load(path))
        expected = float(metrics[row["metric"]][int(row["joint"]) - 1])
        assert float(row["measured"]) == pytest.approx(expected, rel=1e-12)
        assert float(row["measured"]) != pytest.approx(float(row["printed"]), rel=1e-3)
        checked += 1
    assert checked == 8
    # every printed string of thesis_tables.py appears verbatim in the report, CSV and JSON
    printed_csv = {(r["table"], r["run"], r["metric"], r["joint"]): r["printed"] for r in rows}
    printed_json = {
        (c["table"], c["run"], c["metric"], str(c["joint"])): c["printed"] for c in data["cells"]
    }
    for t, spec in TABLES.items():
        section = text.split(f"## Table {t} — ")[1].split("\n## ")[0]
        for run in spec.runs:
            for metric, vals in run.printed.items():
                line = next(
                    ln
                    for ln in section.splitlines()
                    if ln.startswith(f"| {run.label} ")
                    and METRIC_NAMES[metric] in ln
                    and f"`{run.law}`" in ln
                    and (("(" + run.key.split("/")[0] + ")") in ln if "/" in run.key else True)
                    and f"| {run.theta0} |" in ln
                )
                for j, s in enumerate(vals):
                    assert f"| {s} → **" in line, (t, run.key, metric, s)
                    assert printed_csv[(t, run.key, metric, str(j + 1))] == s
                    assert printed_json[(t, run.key, metric, str(j + 1))] == s


def test_reproduce_cli_one_table(tmp_path, capsys):
    code = main(
        [
            "reproduce",
            "--table",
            "iv",
            "--out",
            str(tmp_path),
            "--duration-scale",
            "0.05",
            "--tables-only",
            "--workers",
            "1",
        ]
    )
    assert code == 0
    text = (tmp_path / "reproduction.md").read_text()
    assert "## Table IV" in text and "## Table III" not in text  # III runs, only for the claims
    assert "Study" not in text
    assert "reproduced Table(s) IV" in capsys.readouterr().out


def test_reproduce_cli_rejects_unknown_table(capsys):
    assert main(["reproduce", "--table", "X"]) == 2
    assert capsys.readouterr().err.startswith("thesis-ctl: error: reproduce: argument --table")


def test_run_one_turns_failures_into_outcomes():
    bad = RunSpec(
        key="bad",
        robot="thesis_2dof_vertical",
        law="berghuis",
        trajectory="ABC",
        duration=0.1,
        dt=1e-3,
    )
    o = run_one(bad)
    assert o.status == "error" and "3 thesis letter" in o.error
    good = RunSpec(
        key="ok",
        robot="thesis_2dof_vertical",
        law="berghuis",
        trajectory="IJ",
        duration=0.05,
        dt=1e-3,
    )
    serial = run_many([good, bad], workers=1)
    parallel = run_many([good, bad], workers=2)
    assert [o.status for o in serial] == [o.status for o in parallel] == ["ok", "error"]
    assert serial[0].metrics["tracking_error_pct"] == parallel[0].metrics["tracking_error_pct"]


def test_compare_table_overlays_and_payload(tmp_path, capsys):
    code = main(
        [
            "compare",
            "--robot",
            "thesis_2dof_payload",
            "--controllers",
            "berghuis,computed_torque,canudas_nonlinear",
            "--duration",
            "0.3",
            "--payload",
            "1.5",
            "--out",
            str(tmp_path),
            "--workers",
            "1",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "plant payload 1.5 kg at 'payload'" in out
    for law in ("berghuis", "computed_torque", "canudas_nonlinear"):
        assert law in out
    data = json.loads((tmp_path / "compare.json").read_text())
    assert [d["controller"] for d in data] == ["berghuis", "computed_torque", "canudas_nonlinear"]
    # the model does not know the extra payload: computed torque no longer tracks exactly
    ct = next(d for d in data if d["controller"] == "computed_torque")
    assert max(ct["metrics"]["tracking_error_pct"]) > 1e-3
    assert {"compare-e_pct.png", "compare-ed.png", "compare-x2_tilde.png"} <= {
        p.name for p in tmp_path.glob("*.png")
    }


def test_compare_unknown_law_fails_before_running(capsys):
    code = main(["compare", "--robot", "ur5", "--controllers", "berghuis,nope"])
    assert code == 2 and "unknown controller 'nope'" in capsys.readouterr().err


def test_bands_contain_the_default_and_the_closest_reading_reproduces(tmp_path):
    """Table IV with --bands (short): every cell's band contains the default reading's number,
    and the closest reading, run alone, gives the number the report gives for it."""
    out = tmp_path / "bands"
    results = reproduce(
        ["IV"], out=out, duration_scale=0.05, workers=2, bands=True, figures=False, check_step=False
    )
    data = json.loads((out / "reproduction.json").read_text())
    cells = [c for c in data["cells"] if c["table"] == "IV"]
    assert cells and all("band_min" in c for c in cells)
    for c in cells:
        assert c["band_min"] <= c["measured"] <= c["band_max"]
        assert c["printed_in_band"] == (c["band_min"] <= float(c["printed"]) <= c["band_max"])
    # a reading that is not the default: bounded's δ = 0.2 is one grid point of three
    assert {g["name"] for g in data["grids"]["IV"]} == {"m_p", "θ̂(0)", "δ"}
    assert len(results["IV"].bands["bounded"]) == 3 * 2 * 3
    cell = next(c for c in cells if c["run"] == "bounded" and c["metric"] == "velocity_error")
    spec = band_spec("IV", "bounded", cell["closest_reading"], duration_scale=0.05)
    alone = run_one(spec)
    assert alone.status == "ok"
    assert alone.metrics["velocity_error"][cell["joint"] - 1] == pytest.approx(
        cell["closest_value"], rel=1e-12
    )
    text = (out / "reproduction.md").read_text()
    assert "claims that hold for some reading" in text
    assert "closest reading (fitted, not printed)" in text


def _fake(key, law, status, divergence=None):
    spec = RunSpec(key=key, robot="thesis_3dof", law=law, trajectory="ABC", duration=1.0, dt=1e-3)
    return RunOutcome(spec, status, {}, None, None, 0.0, divergence)


def test_expected_divergences_are_not_failures():
    spec = TABLES["II"]
    div = {"t": 0.4, "cause": "|q| > 1000"}
    res = TableResult(
        spec,
        1.0,
        1e-3,
        {
            "cosine/half/accel_printed": _fake("a", "accel_printed", "diverged", div),
            "cosine/half/whitcomb": _fake("b", "whitcomb", "diverged", div),
            "cosine/zero/accel": _fake("c", "accel", "ok"),
        },
        {"cosine/zero/accel_printed": _fake("d", "accel_printed", "diverged", div)},
    )
    expected, failures = run_problems({"II": res})
    assert [p["run"] for p in expected] == ["cosine/half/accel_printed"]
    assert expected[0]["expected"] and "C7" in expected[0]["expected"]
    # whitcomb is not expected to diverge; accel_printed from θ̂(0) = 0 is not either
    assert sorted(p["run"] for p in failures) == [
        "cosine/half/whitcomb",
        "cosine/zero/accel_printed",
    ]


def test_reproduce_cli_exit_code_tells_expected_from_unexpected(monkeypatch, tmp_path, capsys):
    import thesis_ctl.reproduce as rp

    div = {"t": 0.4, "cause": "|q| > 1000"}

    def fake(runs):
        def _reproduce(**kwargs):
            return {"II": TableResult(TABLES["II"], 1.0, 1e-3, runs, {})}

        return _reproduce

    ok = {"cosine/half/accel_printed": _fake("a", "accel_printed", "diverged", div)}
    monkeypatch.setattr(rp, "reproduce", fake(ok))
    assert main(["reproduce", "--table", "II", "--out", str(tmp_path / "a")]) == 0
    assert "diverged as documented (accel_printed" in capsys.readouterr().out
    bad = {**ok, "cosine/zero/whitcomb": _fake("b", "whitcomb", "error")}
    monkeypatch.setattr(rp, "reproduce", fake(bad))
    assert main(["reproduce", "--table", "II", "--out", str(tmp_path / "b")]) == 3
    assert "FAILED unexpectedly: II cosine/zero/whitcomb" in capsys.readouterr().out
