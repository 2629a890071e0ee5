"""The documentation site builds with warnings as errors (Sphinx, the `docs` extra)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx", reason="the docs extra (sphinx) is not installed")
pytest.importorskip("myst_parser")
pytest.importorskip("sphinxarg")

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_docs_build_without_warnings(tmp_path):
    out = tmp_path / "html"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            "-d",
            str(tmp_path / "doctrees"),
            str(DOCS),
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    # the pages a reader looks for are there, with content generated from the code
    cli = (out / "cli.html").read_text()
    assert "--animate" in cli and "--controller" in cli  # the argparse reference
    laws = (out / "_generated" / "laws-baselines.html").read_text()
    assert "Berghuis" in laws and "(3.4)" in laws  # the law with its equation numbers
    for page in ("thesis-errata", "performance", "validation", "getting-started"):
        assert (out / f"{page}.html").is_file(), page
    assert (out / "_generated" / "api" / "thesis_ctl.viz.html").is_file()
