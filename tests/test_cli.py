"""thesis-ctl: list, run (table, --json, --out), crosscheck, and one-line errors with exit 2."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from thesis_ctl.cli import main, parse_set
from thesis_ctl.errors import EXIT_DIVERGED, ConfigError


def run_cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_list_shows_laws_arms_and_references(capsys):
    code, out, _ = run_cli(capsys, "list")
    assert code == 0
    for word in ("berghuis", "3.3–3.4", "canudas_nonlinear", "thesis_3dof", "sines", "q,v"):
        assert word in out
    code, out, _ = run_cli(capsys, "list", "--json")
    data = json.loads(out)
    assert "whitcomb" in data["controllers"] and "thesis_2dof_vertical" in data["robots"]


def test_run_prints_the_metrics_table_and_writes_results(capsys, tmp_path):
    code, out, err = run_cli(
        capsys,
        "run",
        "--robot",
        "thesis_2dof_vertical",
        "--controller",
        "berghuis",
        "--trajectory",
        "IJ",
        "--duration",
        "1",
        "--out",
        str(tmp_path),
    )
    assert code == 0, err
    assert "Tracking error (%)" in out and "joint 2" in out
    for name in (
        "result.npz",
        "metrics.json",
        "tracking_error.png",
        "velocity_error.png",
        "parameters.png",
    ):
        assert (tmp_path / name).is_file(), name
    assert (tmp_path / "tracking_error.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["controller"] == "berghuis" and not metrics["diverged"]


def test_run_json_for_an_observer_law(capsys):
    code, out, _ = run_cli(
        capsys,
        "run",
        "--robot",
        "thesis_2dof_vertical",
        "--controller",
        "canudas_nonlinear",
        "--duration",
        "0.5",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    assert data["robot"] == "thesis_2dof_vertical" and data["controller"] == "canudas_nonlinear"
    m = data["metrics"]
    for key in (
        "tracking_error_pct",
        "velocity_error",
        "observation_error_pct",
        "velocity_observation_error",
        "rms_tracking_error",
    ):
        assert len(m[key]) == 2, key
    assert data["diverged"] is False
    assert data["reference"] == "IJ"  # the arm's thesis signals by default


def test_set_overrides_a_gain(capsys):
    code, out, _ = run_cli(
        capsys,
        "run",
        "--robot",
        "thesis_2dof_vertical",
        "--controller",
        "computed_torque",
        "--duration",
        "0.2",
        "--json",
        "--set",
        "Kp=400",
        "--set",
        "Kd=40,40",
    )
    data = json.loads(out)
    assert code == 0 and data["gains"] == {"Kp": [400.0, 400.0], "Kd": [40.0, 40.0]}
    assert max(data["metrics"]["tracking_error_pct"]) < 1e-6


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--robot", "ur55", "--controller", "berghuis"], "unknown robot 'ur55'"),
        (["run", "--robot", "ur5", "--controller", "berghuiss"], "did you mean 'berghuis'"),
        (
            [
                "run",
                "--robot",
                "thesis_2dof_vertical",
                "--controller",
                "berghuis",
                "--set",
                "K1=-1",
            ],
            "positive",
        ),
        (
            [
                "run",
                "--robot",
                "thesis_2dof_vertical",
                "--controller",
                "berghuis",
                "--set",
                "K1=1,2,3",
            ],
            "needs 2 diagonal entries",
        ),
        (
            ["run", "--robot", "thesis_2dof_vertical", "--controller", "berghuis", "--set", "K9=1"],
            "unknown gain",
        ),
        (
            ["run", "--robot", "thesis_2dof_vertical", "--controller", "berghuis", "--set", "K1"],
            "NAME=VALUE",
        ),
        (
            [
                "run",
                "--robot",
                "thesis_2dof_vertical",
                "--controller",
                "berghuis",
                "--trajectory",
                "ABC",
            ],
            "3 thesis letter",
        ),
        (
            [
                "run",
                "--robot",
                "thesis_2dof_vertical",
                "--controller",
                "berghuis",
                "--trajectory",
                "wobble",
            ],
            "unknown trajectory",
        ),
        (["run", "--robot", "/no/such.urdf", "--controller", "berghuis"], "no such URDF file"),
        (["crosscheck", "--robot", "ur5"], "go together"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("thesis-ctl: error: ") and message in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--robot", "ur5", "--controller", "berghuis", "--duration", "-5"], "positive"),
        (["run", "--robot", "ur5", "--controller", "berghuis", "--dt", "0"], "--dt"),
        (["run", "--robot", "ur5", "--controller", "berghuis", "--bogus"], "unrecognized"),
        (["run", "--robot", "ur5", "--controller"], "expected one argument"),
        (["run", "--robot", "ur5"], "required: --controller"),
        (["run", "--robot", "ur5", "--controller", "x", "--theta0", "most"], "invalid choice"),
        (["compare", "--robot", "ur5", "--controllers", "pd", "--duration", "0"], "positive"),
        (["sweep", "--dt", "nan"], "positive finite"),
        (["sweep", "--workers", "0"], ">= 1"),
        (["reproduce", "--table", "X"], "invalid choice"),
        (["reproduce", "--duration-scale", "-1"], "positive"),
        (["crosscheck", "--samples", "x"], "not an integer"),
        (["list", "--jsn"], "unrecognized"),
        (["nosuchcommand"], "invalid choice"),
        ([], "required: COMMAND"),
        (["run", "--robot", "ur5", "--controller", "pd", "--lock-joints", "a=x"], "not a number"),
    ],
)
def test_every_argument_error_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("thesis-ctl: error: ") and message in err, err
    assert err.count("\n") == 1 and "usage:" not in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_output_folder(capsys, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    code, _, err = run_cli(
        capsys,
        "run",
        "--robot",
        "thesis_2dof_vertical",
        "--controller",
        "berghuis",
        "--duration",
        "0.1",
        "--out",
        str(ro / "sub"),
    )
    assert code == 2 and "cannot create output folder" in err


def test_output_path_that_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run_cli(
        capsys,
        "run",
        "--robot",
        "thesis_2dof_vertical",
        "--controller",
        "berghuis",
        "--duration",
        "0.1",
        "--out",
        str(f),
    )
    assert code == 2 and "output folder" in err


def test_debug_shows_the_traceback():
    from thesis_ctl import UnknownNameError

    with pytest.raises(UnknownNameError):
        main(["--debug", "run", "--robot", "ur5", "--controller", "nope"])


def test_crosscheck_passes_on_the_thesis_arms(capsys):
    code, out, _ = run_cli(capsys, "crosscheck", "--samples", "50")
    assert code == 0
    assert out.count("verdict") >= 3 and "all residuals within tolerance" in out


def test_parse_set():
    assert parse_set(["a=1", "b=1,2", "c=[[1,0],[0,2]]"]) == {
        "a": 1.0,
        "b": [1.0, 2.0],
        "c": [[1, 0], [0, 2]],
    }
    with pytest.raises(ConfigError, match="not a number"):
        parse_set(["a=x"])


def test_console_script_is_installed_and_runs():
    exe = shutil.which("thesis-ctl") or os.path.join(os.path.dirname(sys.executable), "thesis-ctl")
    proc = subprocess.run(
        [exe, "run", "--robot", "nope", "--controller", "berghuis"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and proc.stderr.startswith("thesis-ctl: error:")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "crosscheck" in proc.stdout


# ----------------------------------------------------------------------------- user laws
USER_LAWS = '''
import numpy as np
import pinocchio as pin

from thesis_ctl.controllers import Controller


class InverseDynamics(Controller):
    """tau = M(q)(rdd - 20 e' - 100 e) + C(q, v) v + g(q): e'' + 20 e' + 100 e = 0."""

    id = "user_inverse_dynamics"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        a = rdd - 20.0 * (meas.v - rd) - 100.0 * (meas.q - r)
        return pin.rnea(self.robot.model, self.robot.data, meas.q, meas.v, a), np.zeros(0)


class Blowup(Controller):
    """A law that throws the arm: tau = 1e7 (r - q)."""

    id = "user_blowup"
    measures = ("q",)

    def calc(self, t, z, meas, ref):
        return 1e7 * (ref[0] - meas.q), np.zeros(0)


NOT_A_LAW = 42
'''


@pytest.fixture
def user_laws(tmp_path, monkeypatch):
    (tmp_path / "my_laws.py").write_text(USER_LAWS)
    (tmp_path / "broken_laws.py").write_text("raise RuntimeError('oops')\n")
    monkeypatch.syspath_prepend(str(tmp_path))  # spawned workers inherit sys.path
    yield tmp_path
    sys.modules.pop("my_laws", None)


def test_gains_takes_a_user_law_and_locks(user_laws, capsys):
    code, out, _ = run_cli(
        capsys, "gains", "--robot", "thesis_2dof_vertical", "--controller",
        "my_laws:InverseDynamics", "--json",
    )  # fmt: skip
    assert code == 0 and json.loads(out)["controller"] == "user_inverse_dynamics"
    code, out, _ = run_cli(
        capsys, "gains", "--robot", "ur5", "--lock-joints", "wrist_3_joint=0.25",
        "--controller", "computed_torque", "--json",
    )  # fmt: skip
    assert code == 0 and len(json.loads(out)["bounds"]["velocity_limit"]) == 5


def test_user_law_on_run_compare_and_sweep(user_laws, capsys):
    law = "my_laws:InverseDynamics"
    code, out, _ = run_cli(
        capsys, "run", "--robot", "thesis_2dof_vertical", "--controller", law,
        "--duration", "0.3", "--json",
    )  # fmt: skip
    data = json.loads(out)
    # exact model, e(0) = ė(0) = 0: e'' + 20 e' + 100 e = 0 keeps e = 0 up to rounding
    assert code == 0 and data["controller"] == "user_inverse_dynamics"
    assert max(data["metrics"]["tracking_error_pct"]) < 1e-6
    code, out, _ = run_cli(
        capsys, "compare", "--robot", "thesis_2dof_vertical", "--controllers",
        f"{law},pd_gravity", "--duration", "0.2", "--workers", "2", "--json",
    )  # fmt: skip
    records = json.loads(out)
    assert code == 0 and [r["status"] for r in records] == ["ok", "ok"]
    assert records[0]["controller"] == law
    assert max(records[0]["metrics"]["tracking_error_pct"]) < 1e-6
    code, out, _ = run_cli(
        capsys, "sweep", "--robots", "thesis_2dof_vertical", "--controllers", law,
        "--seeds", "0,1", "--velocity-noise", "0.01", "--duration", "0.1", "--workers", "2",
        "--out", str(user_laws / "sweep"), "--no-plot", "--json",
    )  # fmt: skip
    summary = json.loads(out)
    assert code == 0 and summary["status"] == {"ok": 2}


@pytest.mark.parametrize(
    ("law", "message"),
    [
        ("my_laws:Nope", "has no attribute 'Nope'"),
        ("my_laws:NOT_A_LAW", "not a subclass of thesis_ctl.controllers.Controller"),
        ("os:path", "not a subclass"),
        ("no_such_module_xyz:Law", "cannot import 'no_such_module_xyz'"),
        ("my_laws:", "MODULE:CLASS"),
        ("broken_laws:Law", "importing 'broken_laws' failed: RuntimeError: oops"),
    ],
)
def test_bad_user_law_is_one_line(user_laws, capsys, law, message):
    for argv in (
        ["run", "--robot", "thesis_2dof_vertical", "--controller", law],
        ["compare", "--robot", "thesis_2dof_vertical", "--controllers", f"pd_gravity,{law}"],
        ["sweep", "--robots", "thesis_2dof_vertical", "--controllers", law, "--out",
         str(user_laws / "s")],
    ):  # fmt: skip
        code, out, err = run_cli(capsys, *argv)
        assert code == 2 and out == "" and err.count("\n") == 1, (argv, err)
        assert err.startswith("thesis-ctl: error: ") and message in err, err


def test_user_law_from_the_current_directory_in_the_console_script(tmp_path):
    (tmp_path / "my_laws.py").write_text(USER_LAWS)
    exe = shutil.which("thesis-ctl") or os.path.join(os.path.dirname(sys.executable), "thesis-ctl")
    proc = subprocess.run(
        [exe, "run", "--robot", "thesis_2dof_vertical", "--controller",
         "my_laws:InverseDynamics", "--duration", "0.05", "--json"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["controller"] == "user_inverse_dynamics"


# ----------------------------------------------------------------------------- exit codes
def test_a_diverged_run_exits_3_and_says_what_to_try(capsys):
    argv = ["run", "--robot", "panda", "--controller", "computed_torque", "--set", "Kp=1e8"]
    code, out, err = run_cli(capsys, *argv, "--dt", "0.01", "--json")
    assert code == EXIT_DIVERGED == 3
    data = json.loads(out)
    assert data["diverged"] is True and data["divergence"]["cause"]
    assert "--dt 0.001" in data["divergence"]["hint"] and "--dt 0.001" in err
    code, out, err = run_cli(capsys, *argv, "--dt", "0.01")
    assert code == 3 and "DIVERGED at t = " in out


def test_compare_and_sweep_exit_3_when_any_run_diverged(user_laws, capsys):
    code, out, _ = run_cli(
        capsys, "compare", "--robot", "thesis_2dof_vertical", "--controllers",
        "pd_gravity,my_laws:Blowup", "--duration", "0.2", "--dt", "0.001", "--workers", "1",
        "--json",
    )  # fmt: skip
    assert code == 3
    records = json.loads(out)
    assert [r["status"] for r in records] == ["ok", "diverged"]
    assert records[1]["divergence"]["cause"] and records[1]["divergence"]["t"] < 0.2
    argv = ["sweep", "--robots", "thesis_2dof_vertical", "--controllers", "my_laws:Blowup",
            "--duration", "0.1", "--dt", "0.001", "--workers", "1", "--out",
            str(user_laws / "s"), "--no-plot"]  # fmt: skip
    code, out, err = run_cli(capsys, *argv)
    assert code == 3 and "1 diverged" in err
    assert run_cli(capsys, *argv)[0] == 3  # resumed: the table still holds the divergence


def test_reproduce_exit_code_counts_only_unexpected_failures(monkeypatch, tmp_path, capsys):
    import thesis_ctl.reproduce as rp
    from thesis_ctl.cli.compare import exit_code
    from thesis_ctl.experiments import RunOutcome, RunSpec
    from thesis_ctl.reproduce import TableResult, run_problems
    from thesis_ctl.thesis_tables import TABLES

    def outcome(law, status):
        spec = RunSpec(key=law, robot="thesis_3dof", law=law, trajectory="ABC", duration=1, dt=1)
        return RunOutcome(spec, status, divergence={"t": 0.5, "cause": "x"})

    # the documented divergence: Table II, accel_printed from ½θ* on the cosine signals
    res = TableResult(TABLES["II"], 1.0, 1e-3, {}, {})
    res.coarse["cosine/half/accel_printed"] = outcome("accel_printed", "diverged")
    expected, failures = run_problems({"II": res})
    assert len(expected) == 1 and exit_code(failures) == 0
    res.fine["cosine/half/whitcomb"] = outcome("whitcomb", "diverged")
    assert exit_code(run_problems({"II": res})[1]) == 3
    res.fine["exponential/half/whitcomb"] = outcome("whitcomb", "error")
    assert exit_code(run_problems({"II": res})[1]) == 1
    monkeypatch.setattr(rp, "reproduce", lambda **kw: {"II": res})
    assert main(["reproduce", "--table", "II", "--out", str(tmp_path)]) == 3
    out = capsys.readouterr()
    assert "1 run(s) diverged as documented (accel_printed" in out.out
    assert "2 run(s) FAILED unexpectedly: II cosine/half/whitcomb (dt/2)" in out.out
    res.fine.clear()
    assert main(["reproduce", "--table", "II", "--out", str(tmp_path)]) == 0


# ----------------------------------------------------------------------------- lock joints
def test_lock_joints(capsys):
    from thesis_ctl.experiments import load_arm

    argv = ["run", "--robot", "ur5", "--controller", "pd_gravity", "--duration", "0.02"]
    code, out, _ = run_cli(capsys, *argv, "--json", "--lock-joints", "wrist_3_joint")
    assert code == 0 and len(json.loads(out)["metrics"]["tracking_error_pct"]) == 5
    code, _, err = run_cli(capsys, *argv, "--lock-joints", "wrist_9_joint")
    assert code == 2 and "'wrist_9_joint'" in err and err.count("\n") == 1
    robot = load_arm("ur5", {"wrist_3_joint": 0.0, "wrist_2_joint": None})
    assert robot.n == 4 and robot.locked_joints["wrist_3_joint"] == 0.0
    robot = load_arm("ur5", {"wrist_3_joint": 0.5})
    assert robot.locked_joints["wrist_3_joint"] == 0.5
    argv = [*argv, "--json", "--lock-joints", "wrist_3_joint=0.5,wrist_2_joint"]
    code, out, _ = run_cli(capsys, *argv)
    assert code == 0 and len(json.loads(out)["metrics"]["tracking_error_pct"]) == 4


def test_parse_lock_joints():
    from thesis_ctl.cli.common import parse_lock_joints

    assert parse_lock_joints("a, b=0.5,c=-1e-1") == {"a": None, "b": 0.5, "c": -0.1}
    assert parse_lock_joints("") == {}
    for bad in ("a,a", "=1", "a=x", "a=inf"):
        with pytest.raises(ConfigError, match="--lock-joints"):
            parse_lock_joints(bad)


# ----------------------------------------------------------------------------- SIGKILL
def test_reproduce_killed_mid_run_resumes_to_the_uninterrupted_report(tmp_path):
    from tests.test_sweep import _thesis_ctl, kill_when, no_temporaries

    argv = [_thesis_ctl(), "reproduce", "--table", "VII", "--tables-only",
            "--duration-scale", "0.05", "--workers", "1"]  # fmt: skip
    killed = tmp_path / "killed"
    runs = killed / "runs"

    def one_run_done():
        return runs.is_dir() and any(runs.glob("*.json"))

    assert kill_when([*argv, "--out", str(killed)], one_run_done), "finished before the kill"
    done = {p.name: p.read_bytes() for p in runs.glob("*.json")}
    assert done and not (killed / "reproduction.csv").exists()
    subprocess.run([*argv, "--out", str(killed)], check=True, capture_output=True, timeout=300)
    for name, data in done.items():  # not redone: the outcome (with its wall time) is kept
        assert (runs / name).read_bytes() == data
    assert len(list(runs.glob("*.json"))) == len(list(runs.glob("*.npz"))) > len(done)
    assert no_temporaries(killed)
    whole = tmp_path / "whole"
    subprocess.run([*argv, "--out", str(whole)], check=True, capture_output=True, timeout=300)
    assert (killed / "reproduction.csv").read_text() == (whole / "reproduction.csv").read_text()


def test_every_command_prints_its_help(capsys):
    """`thesis-ctl COMMAND --help` formats (argparse %-expands help strings: a bare "%" in one
    crashed `compare --help` and `sweep --help`)."""
    from thesis_ctl.cli import build_parser, main

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    assert {"run", "compare", "sweep", "gains", "reproduce"} <= set(sub.choices)
    for name in sub.choices:
        with pytest.raises(SystemExit) as exc:
            main([name, "--help"])
        assert exc.value.code == 0, name
        assert "usage:" in capsys.readouterr().out, name
