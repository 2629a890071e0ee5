"""The scripts in examples/ run as a newcomer would run them (short durations) and write what
they say they write."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(tmp_path: Path, script: str, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=240,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return proc.stdout


def _assert_figure(path: Path) -> None:
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # curves, not an empty canvas


def test_thesis_law_on_ur5_with_a_plot(tmp_path):
    out = _run(tmp_path, "ur5_thesis_law.py", "--duration", "0.3", "--out", "ur5.png")
    assert "max tracking error per joint (%)" in out
    _assert_figure(tmp_path / "ur5.png")


def test_user_written_law_through_the_cli(tmp_path):
    out = _run(
        tmp_path, "my_law.py", "run", "--robot", "thesis_3dof", "--controller", "my_pd_ff",
        "--duration", "0.3", "--out", "run", "--no-plots",
    )  # fmt: skip
    assert out.startswith("my_pd_ff on thesis_3dof")
    assert (tmp_path / "run" / "metrics.json").is_file()


def test_sweep_on_a_dask_local_cluster_with_its_plot(tmp_path):
    pytest.importorskip("distributed")
    out = _run(tmp_path, "dask_sweep.py", "--out", "sw", "--duration", "0.1", "--workers", "1")
    assert "Dask scheduler at tcp://127.0.0.1:" in out
    import pandas as pd

    table = pd.read_csv(tmp_path / "sw" / "results.csv")
    assert len(table) == 12 and set(table["controller"]) == {"berghuis", "whitcomb"}
    _assert_figure(tmp_path / "sw" / "summary.png")
