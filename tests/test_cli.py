"""thesis-ctl: list, run (table, --json, --out), crosscheck, and one-line errors with exit 2."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from thesis_ctl.cli import main, parse_set
from thesis_ctl.errors import ConfigError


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
