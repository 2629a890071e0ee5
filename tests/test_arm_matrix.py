"""A CI slice of ``scripts/arm_matrix.py`` (issue 11): a few arms × every law, short runs.

Each case is one matrix cell, computed by the script's own worker (its step, :func:`safe_dt`,
the default gains, plant and ``sines`` reference, θ̂(0) = 0) and judged by its own
:func:`verdict`: no divergence and worst-joint tracking error ≤ 10 % (pd_gravity ≤ 30 %,
accel_printed exempt). At DURATION the transient weighs more than in the 1 s matrix of
docs/arms.md, so this slice has its own known failures: they are listed in KNOWN_FAILURES,
xfail with strict=True — a fix makes them XPASS and fails the test, so the list is kept true.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

import pytest

from thesis_ctl.controllers import REGISTRY

ARMS = ("ur5", "z1")
DURATION = 0.2

#: (law, arm) → why it misses the target today (measured with this file's DURATION).
KNOWN_FAILURES: dict[tuple[str, str], str] = {}


@functools.cache
def _script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "arm_matrix.py"
    spec = importlib.util.spec_from_file_location("arm_matrix", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cases():
    for arm in ARMS:
        for law in REGISTRY:
            reason = KNOWN_FAILURES.get((law, arm))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            yield pytest.param(law, arm, id=f"{arm}-{law}", marks=marks)


def test_known_failures_are_cells_of_the_slice():
    assert {a for _, a in KNOWN_FAILURES} <= set(ARMS)
    assert {law for law, _ in KNOWN_FAILURES} <= set(REGISTRY)


@pytest.mark.parametrize(("law", "arm"), list(_cases()))
def test_cell_meets_target(law, arm):
    mod = _script()
    dt, (out,) = mod._cell((arm, law, ("zero",), DURATION, None))
    worst = max(out.metrics["tracking_error_pct"]) if out.status == "ok" else None
    detail = f"{arm}/{law}: {out.status}, worst {worst}, dt {dt:.2g}, {out.divergence or ''}"
    if law not in mod.EXEMPT:
        assert out.status == "ok", detail
    assert mod.verdict(law, out.status, worst), detail


def test_the_unsatisfiable_exemption_needs_gains_to_show_it():
    """bounded_printed's 5.15 W has no gravity column: on an arm with gravity `gains` reports
    "W represents g" failing for any gains, with max‖g‖ as its right side; a planar arm
    without gravity along its joints (asr_twodof) gets no exemption."""
    import numpy as np

    from thesis_ctl.loading import load_robot

    mod = _script()
    why = mod.unsatisfiable_on("ur5", "bounded_printed")
    assert why is not None and why.startswith("W represents g")
    ur5 = load_robot("ur5")
    g_home = float(np.linalg.norm(ur5.g(ur5.q_home)))
    assert g_home > 0 and float(why.rsplit(" vs ", 1)[1]) >= g_home  # ≥ ‖g‖ at one posture
    assert mod.unsatisfiable_on("asr_twodof", "bounded_printed") is None
    assert mod.unsatisfiable_on("ur5", "bounded") is None  # only the listed law
