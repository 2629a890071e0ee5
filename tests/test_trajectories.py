"""Reference trajectories: thesis signals A–J (eqs. 5.7–5.10), generic references, the SPEC parser.

Every value is checked against an independent computation: the printed formulas rewritten here
from the thesis text, central finite differences, SymPy derivatives of the printed formulas,
hand-derived closed forms at the G/H breakpoints, and the quintic's known midpoint values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thesis_ctl.errors import ThesisCtlError, TrajectoryError, UnknownNameError
from thesis_ctl.trajectories import (
    THESIS_LETTERS,
    Reference,
    available_references,
    constant,
    make_reference,
    quintic,
    sum_of_sines,
    thesis_default_letters,
    thesis_reference,
    thesis_signal,
)

PI = math.pi

# ---------------------------------------------------------------------------------------------
# The printed formulas, written again from the thesis text (lines 1457–1499), independently of
# the module. PRINTED["G"] uses the corrected rise 1.633279 (what the module implements by
# default); g_printed the rise exactly as printed, 1.633539.
# ---------------------------------------------------------------------------------------------
PRINTED = {
    "A": lambda t: PI / 2 - 0.45 * math.cos(2 * PI * t),
    "B": lambda t: PI / 1.6 - 0.5 * math.cos(2 * PI * t),
    "C": lambda t: PI / 2 - 0.2 * math.cos(2 * PI * t),
    "D": lambda t: (PI / 2) * (1 - (1 + 3 * t) * math.exp(-3 * t)),
    "E": lambda t: (PI / 3) * (1 - (1 + 3 * t) * math.exp(-3 * t)),
    "F": lambda t: (PI / 2) * (1 - (1 + 3 * t) * math.exp(-3 * t)),
    "I": lambda t: 0.1 * math.cos(3 * PI / 10 * t),
    "J": lambda t: 0.3 * math.cos(7 * PI / 10 * t),
}


def g_formula(t: float, rise: float) -> float:
    if t <= 0.4:
        return -1.3454742 + 0.1027998 * math.cos(1.3156 * PI * t)
    if t <= 1.5:
        x = 2 * PI / 1.1 * (t - 0.4)
        return -1.3538518 + rise / (2 * PI) * (x - math.sin(x))
    return 0.2794272


def h_formula(t: float) -> float:
    if t <= 1.5:
        return 1.0192722 + 0.7703882 / 2 * (1 - math.sin(3 * PI / 2 + PI / 0.75 * (t - 0.75)))
    return 1.0192722


PRINTED["G"] = lambda t: g_formula(t, 1.633279)
PRINTED["H"] = h_formula


def g_printed(t: float) -> float:
    return g_formula(t, 1.633539)


BREAKS = {"G": (0.4, 1.5), "H": (1.5,)}


def _sample_times(rng, k=200, t_max=4.0, avoid=(), gap=1e-3):
    t = np.concatenate([np.linspace(0.0, t_max, 81), rng.uniform(0.0, t_max, k)])
    for b in avoid:
        t = t[np.abs(t - b) > gap]
    return t


def _at(sig, t: float) -> tuple[float, float, float]:
    """(r, ṙ, r̈) of one signal at one time, as floats."""
    r, rd, rdd = sig.evaluate(np.array([t]))
    return float(r[0]), float(rd[0]), float(rdd[0])


def _scalar_stack(ref: Reference, t):
    out = [ref(x) for x in t]
    return tuple(np.array([o[i] for o in out]) for i in range(3))


# ---------------------------------------------------------------------------------------------
# Values against the printed closed forms
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("letter", list(THESIS_LETTERS))
def test_values_match_printed_formula(letter, rng):
    sig = thesis_signal(letter)
    t = _sample_times(rng, t_max=6.0)
    expected = np.array([PRINTED[letter](x) for x in t])
    one_by_one = np.array([_at(sig, float(x))[0] for x in t])
    vector = sig.evaluate(t)[0]
    # Same formula, different operation order: a few ulps of |r| ≤ 2.
    np.testing.assert_allclose(vector, expected, rtol=0, atol=2e-15)
    # One form: a time alone gives the same float as in an array of times.
    assert one_by_one.tobytes() == vector.tobytes()


def test_g_as_printed_matches_print(rng):
    t = _sample_times(rng, t_max=3.0)
    sig = thesis_signal("G", as_printed=True)
    expected = np.array([g_printed(x) for x in t])
    np.testing.assert_allclose(sig.evaluate(t)[0], expected, rtol=0, atol=2e-15)
    # All other letters are the same objects' formulas in both tables.
    for c in THESIS_LETTERS.replace("G", ""):
        a, b = thesis_signal(c), thesis_signal(c, as_printed=True)
        assert a.evaluate(t)[0].tolist() == b.evaluate(t)[0].tolist()


def test_thesis_starting_points():
    """Hand-computed values at t = 0 (r, ṙ, r̈), independent of both formula codings."""
    expected = {
        "A": (PI / 2 - 0.45, 0.0, 0.45 * (2 * PI) ** 2),
        "B": (PI / 1.6 - 0.5, 0.0, 0.5 * (2 * PI) ** 2),
        "C": (PI / 2 - 0.2, 0.0, 0.2 * (2 * PI) ** 2),
        "D": (0.0, 0.0, (PI / 2) * 9),
        "E": (0.0, 0.0, (PI / 3) * 9),
        "F": (0.0, 0.0, (PI / 2) * 9),
        "G": (-1.2426744, 0.0, -0.1027998 * (1.3156 * PI) ** 2),
        "H": (1.0192722, 0.0, 0.7703882 / 2 * (PI / 0.75) ** 2),
        "I": (0.1, 0.0, -0.1 * (0.3 * PI) ** 2),
        "J": (0.3, 0.0, -0.3 * (0.7 * PI) ** 2),
    }
    for c, exp in expected.items():
        np.testing.assert_allclose(_at(thesis_signal(c), 0.0), exp, rtol=1e-13, atol=1e-15)


# ---------------------------------------------------------------------------------------------
# Derivatives: finite differences and SymPy
# ---------------------------------------------------------------------------------------------
FD_STEP = 1e-5
# Central difference error ≤ h²/6·max|f'''| + eps·max|f|/h. Over all ten signals
# max|r'''| ≤ 0.5·(2π)³ ≈ 124 and max|r''''| ≤ 0.5·(2π)⁴ ≈ 780 (the B cosine; G's cycloid gives
# (B/2π)Ω⁴ ≈ 277, H's (A/2)(π/0.75)⁴ ≈ 119), and |r|, |ṙ| ≤ 3.2: error ≤ 1.3e-8 + 7e-11.
FD_ATOL = 2e-8


def _central(f, t, h=FD_STEP):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("letter", list(THESIS_LETTERS))
def test_derivatives_match_finite_differences(letter, rng):
    sig = thesis_signal(letter)
    t = _sample_times(rng, k=300, t_max=4.0, avoid=BREAKS.get(letter, ()), gap=10 * FD_STEP)
    _, rd, rdd = sig.evaluate(t)
    np.testing.assert_allclose(rd, _central(lambda x: sig.evaluate(x)[0], t), rtol=0, atol=FD_ATOL)
    np.testing.assert_allclose(rdd, _central(lambda x: sig.evaluate(x)[1], t), rtol=0, atol=FD_ATOL)
    # The derivative is not trivially zero where the signal moves (guards a vacuous pass).
    assert np.max(np.abs(rd)) > 0.05


def test_derivatives_match_sympy():
    """Exact symbolic derivatives of the printed pieces, to rounding (tighter than FD)."""
    import sympy as sp  # a declared test dependency: missing, the test fails (never skips)

    t = sp.symbols("t", real=True)
    pi = sp.pi
    num = sp.Float
    exprs = {
        "A": pi / 2 - num("0.45") * sp.cos(2 * pi * t),
        "B": pi / num("1.6") - num("0.5") * sp.cos(2 * pi * t),
        "C": pi / 2 - num("0.2") * sp.cos(2 * pi * t),
        "D": (pi / 2) * (1 - (1 + 3 * t) * sp.exp(-3 * t)),
        "E": (pi / 3) * (1 - (1 + 3 * t) * sp.exp(-3 * t)),
        "F": (pi / 2) * (1 - (1 + 3 * t) * sp.exp(-3 * t)),
        "I": num("0.1") * sp.cos(3 * pi / 10 * t),
        "J": num("0.3") * sp.cos(7 * pi / 10 * t),
        "G1": num("-1.3454742") + num("0.1027998") * sp.cos(num("1.3156") * pi * t),
        "G2": num("-1.3538518")
        + num("1.633279")
        / (2 * pi)
        * (2 * pi / num("1.1") * (t - num("0.4")) - sp.sin(2 * pi / num("1.1") * (t - num("0.4")))),
        "H1": num("1.0192722")
        + num("0.7703882") / 2 * (1 - sp.sin(3 * pi / 2 + pi / num("0.75") * (t - num("0.75")))),
    }
    windows = {"G1": (0.0, 0.39), "G2": (0.41, 1.49), "H1": (0.0, 1.49)}
    times = np.linspace(0.0, 3.0, 13)
    for key, e in exprs.items():
        letter = key[0]
        lo, hi = windows.get(key, (0.0, 3.0))
        funcs = [sp.lambdify(t, d, "math") for d in (e, sp.diff(e, t), sp.diff(e, t, 2))]
        for x in lo + (hi - lo) * times / 3.0:
            got = _at(thesis_signal(letter), float(x))
            want = [f(float(x)) for f in funcs]
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13, err_msg=f"{key} t={x}")


# ---------------------------------------------------------------------------------------------
# Call at one time vs vectorised evaluate; output layout
# ---------------------------------------------------------------------------------------------
def _all_references():
    lo, hi = np.array([-2.0, -1.0, 0.0]), np.array([2.0, 3.0, 0.5])
    return [
        thesis_reference(THESIS_LETTERS),
        thesis_reference("GH", as_printed=True),
        sum_of_sines(lo, hi, seed=3),
        quintic([0.0, 1.0, -1.0], [1.0, -2.0, 0.5], 2.0),
        constant([0.1, -0.2]),
    ]


@pytest.mark.parametrize("ref", _all_references(), ids=lambda r: r.name)
def test_call_equals_evaluate(ref, rng):
    breaks = [b for b in ref.breakpoints]
    edges = [np.nextafter(b, -np.inf) for b in breaks] + [np.nextafter(b, np.inf) for b in breaks]
    t = np.concatenate([[-0.5, 0.0, 3.0, 20.0], breaks, edges, rng.uniform(-0.5, 6.0, 300)])
    vec = ref.evaluate(t)
    sca = _scalar_stack(ref, t)
    for v, s in zip(vec, sca, strict=True):
        assert v.shape == (t.size, ref.n)
        # one vector form per signal: a call at one time is bit-identical to the array's row
        assert s.tobytes() == v.tobytes()


def test_call_output_layout():
    ref = thesis_reference("ABC")
    r, rd, rdd = ref(0.3)
    for a in (r, rd, rdd):
        assert a.shape == (3,) and a.dtype == np.float64 and a.flags.c_contiguous
    r[:] = 99.0  # callers may modify what they got: it must not leak into the next call
    r2, rd2, _ = ref(0.3)
    assert np.all(r2 != 99.0) and np.array_equal(rd2, rd)
    assert ref(np.float64(0.3))[0].tolist() == r2.tolist()


def test_evaluate_shapes_and_errors():
    ref = thesis_reference("IJ")
    r, rd, rdd = ref.evaluate(0.5)
    assert r.shape == rd.shape == rdd.shape == (1, 2)
    assert ref.evaluate([])[0].shape == (0, 2)
    assert ref.evaluate([0.0, 1.0, 2.0])[0].shape == (3, 2)
    with pytest.raises(TrajectoryError, match=r"1-D array of times, got shape \(2, 2\)"):
        ref.evaluate(np.zeros((2, 2)))


# ---------------------------------------------------------------------------------------------
# G and H breakpoints (docs/thesis-errata.md, D2–D4)
# ---------------------------------------------------------------------------------------------
def _jump(sig, tb):
    left = np.array(_at(sig, tb))  # value convention: the earlier piece applies at tb
    right = np.array(_at(sig, math.nextafter(tb, math.inf)))
    return right - left


def test_g_breakpoint_at_0_4_kept_as_printed():
    w = 1.3156 * PI
    x = 0.4 * w
    # Independent: left limit from the cosine piece; the cycloid starts at rest at −1.3538518.
    left = (
        -1.3454742 + 0.1027998 * math.cos(x),
        -0.1027998 * w * math.sin(x),
        -0.1027998 * w * w * math.cos(x),
    )
    expected = np.array([-1.3538518, 0.0, 0.0]) - np.array(left)
    jump = _jump(thesis_signal("G"), 0.4)
    np.testing.assert_allclose(jump, expected, rtol=1e-9, atol=1e-12)
    # The documented numbers.
    np.testing.assert_allclose(jump, [8.7147e-05, 0.42343689, -0.14459772], rtol=1e-5)
    # Value convention: at exactly 0.4 the cosine piece.
    assert _at(thesis_signal("G"), 0.4)[0] == pytest.approx(left[0], abs=1e-15)


def test_g_breakpoint_at_1_5():
    # As used (rise 1.633279): r, ṙ, r̈ all continuous.
    np.testing.assert_allclose(_jump(thesis_signal("G"), 1.5), 0.0, atol=1e-9)
    # As printed (rise 1.633539): r jumps by 0.2794272 − (−1.3538518 + 1.633539) = −2.6e-4,
    # ṙ and r̈ continuous (the cycloid ends at rest).
    jump = _jump(thesis_signal("G", as_printed=True), 1.5)
    np.testing.assert_allclose(jump, [-2.6e-4, 0.0, 0.0], rtol=0, atol=1e-9)
    assert jump[0] == pytest.approx(0.2794272 - (-1.3538518 + 1.633539), rel=1e-12)


def test_g_correction_is_small_and_local(rng):
    t = np.concatenate([np.linspace(0, 3, 3001), rng.uniform(0, 3, 200)])
    used = thesis_signal("G").evaluate(t)
    printed = thesis_signal("G", as_printed=True).evaluate(t)
    diff = [np.abs(u - p) for u, p in zip(used, printed, strict=True)]
    assert np.all(diff[0][t <= 0.4] == 0.0) and np.all(diff[0][t > 1.5] == 0.0)
    # (ΔB/2π)(x − sin x), ΔB/2π·Ω(1 − cos x), ΔB/2π·Ω² sin x with ΔB = 2.6e-4, Ω = 2π/1.1.
    omega = 2 * PI / 1.1
    k = 2.6e-4 / (2 * PI)
    assert diff[0].max() <= 2.6e-4 * (1 + 1e-9)
    assert diff[1].max() <= 2 * k * omega * (1 + 1e-9)
    assert diff[2].max() <= k * omega**2 * (1 + 1e-9)


def test_g_h_constants_are_round_degrees():
    """The evidence for the G correction: eq. 5.9's constants are hundredths of a degree."""
    deg = 180 / PI
    for c in (-1.3454742, 0.1027998, -1.3538518, 0.2794272, 1.0192722, 0.7703882, 1.633279):
        assert abs(c * deg * 100 - round(c * deg * 100)) < 1e-3, c
    assert abs(1.633539 * deg * 100 - round(1.633539 * deg * 100)) > 0.4  # 93.5949°
    assert (0.2794272 - -1.3538518) * deg == pytest.approx(93.58, abs=1e-5)


def test_h_breakpoint_at_1_5():
    jump = _jump(thesis_signal("H"), 1.5)
    # r and ṙ continuous; r̈ drops from (A/2)(π/0.75)² sin(5π/2) to 0.
    np.testing.assert_allclose(jump[:2], 0.0, atol=1e-9)
    assert jump[2] == pytest.approx(-(0.7703882 / 2) * (PI / 0.75) ** 2, rel=1e-12)
    assert jump[2] == pytest.approx(-6.7586016, rel=1e-7)
    # t = 0.75 is the smooth peak, not a breakpoint.
    r, rd, _ = _at(thesis_signal("H"), 0.75)
    assert r == pytest.approx(1.0192722 + 0.7703882, abs=1e-15) and abs(rd) < 1e-15
    assert np.allclose(_jump(thesis_signal("H"), 0.75), 0.0, atol=1e-9)


def test_hold_after_last_breakpoint():
    ref = thesis_reference("GH")
    r, rd, rdd = ref.evaluate(np.linspace(1.5 + 1e-12, 50.0, 100))
    assert np.all(r == np.array([0.2794272, 1.0192722])) and not rd.any() and not rdd.any()
    assert ref.breakpoints == (0.4, 1.5)
    assert thesis_reference("ABC").breakpoints == ()


# ---------------------------------------------------------------------------------------------
# sum_of_sines
# ---------------------------------------------------------------------------------------------
finite_limit = st.floats(-10.0, 10.0, allow_nan=False)
width = st.floats(1e-3, 20.0, allow_nan=False)


@st.composite
def limits(draw):
    n = draw(st.integers(1, 7))
    lo = np.array([draw(finite_limit) for _ in range(n)])
    hi = lo + np.array([draw(width) for _ in range(n)])
    # Some limits absent (continuous joints): ±inf or Pinocchio's ±DBL_MAX.
    for j in range(n):
        kind = draw(st.sampled_from(["finite", "finite", "both", "lower", "upper", "dblmax"]))
        if kind in ("both", "lower"):
            lo[j] = -np.inf
        if kind in ("both", "upper"):
            hi[j] = np.inf
        if kind == "dblmax":
            lo[j], hi[j] = -np.finfo(float).max, np.finfo(float).max
    return lo, hi


@settings(max_examples=60, deadline=None)
@given(
    lim=limits(),
    n_harmonics=st.integers(1, 5),
    frequency=st.floats(0.05, 2.0),
    fraction=st.floats(0.01, 0.99),
    seed=st.integers(0, 2**31),
)
def test_sum_of_sines_strictly_inside_limits(lim, n_harmonics, frequency, fraction, seed):
    lo, hi = lim
    ref = sum_of_sines(
        lo,
        hi,
        n_harmonics=n_harmonics,
        base_frequency=frequency,
        amplitude_fraction=fraction,
        seed=seed,
    )
    # Effective range, written independently of the module's rule.
    elo, ehi = lo.copy(), hi.copy()
    free_lo, free_hi = np.abs(lo) >= 1e10, np.abs(hi) >= 1e10
    elo[free_lo & free_hi], ehi[free_lo & free_hi] = -PI, PI
    elo[free_lo & ~free_hi] = hi[free_lo & ~free_hi] - 2 * PI
    ehi[free_hi & ~free_lo] = lo[free_hi & ~free_lo] + 2 * PI
    centre, half = (elo + ehi) / 2, (ehi - elo) / 2
    # r is periodic with the fundamental's period: a dense grid over one period covers it.
    t = np.linspace(0.0, 1.0 / frequency, 4001)
    r, _, _ = ref.evaluate(t)
    assert np.all(r > elo) and np.all(r < ehi)
    assert np.all(np.abs(r - centre) <= fraction * half * (1 + 1e-12) + 1e-14)
    assert ref.n == lo.size and np.isfinite(r).all()


def test_sum_of_sines_derivatives_and_determinism(rng):
    lo, hi = np.array([-1.0, -3.0, 0.2]), np.array([1.0, 0.0, 0.4])
    ref = sum_of_sines(lo, hi, n_harmonics=4, base_frequency=0.3, seed=11)
    t = rng.uniform(0.0, 10.0, 200)
    r, rd, rdd = ref.evaluate(t)
    # Here max|r'''| ≤ 0.4·1.5·(2π·1.2)³ ≈ 260, |r| ≤ 3: FD error ≤ 5e-9 with h = 1e-5.
    np.testing.assert_allclose(rd, _central(lambda x: ref.evaluate(x)[0], t), atol=2e-8)
    np.testing.assert_allclose(rdd, _central(lambda x: ref.evaluate(x)[1], t), atol=1e-7)
    again = sum_of_sines(lo, hi, n_harmonics=4, base_frequency=0.3, seed=11).evaluate(t)
    assert np.array_equal(again[0], r)
    other = sum_of_sines(lo, hi, n_harmonics=4, base_frequency=0.3, seed=12).evaluate(t)
    assert not np.array_equal(other[0], r)
    assert ref.name == "sines(harmonics=4,frequency=0.3,seed=11)"
    assert sum_of_sines(lo, hi).name == "sines(seed=0)"


def test_sum_of_sines_peak_reaches_the_bound():
    """The amplitudes add up to fraction·half-range: the bound is tight, not just respected."""
    ref = sum_of_sines([-1.0], [1.0], n_harmonics=1, amplitude_fraction=0.5)
    r = ref.evaluate(np.linspace(0.0, 5.0, 20001))[0]
    assert r.max() == pytest.approx(0.5, abs=1e-6) and r.min() == pytest.approx(-0.5, abs=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lower": [0.0, 1.0], "upper": [1.0, 1.0]}, "joint 1: lower limit 1 is not below"),
        ({"lower": [0.0], "upper": [1.0, 2.0]}, "upper limits has 2 entries, expected 1"),
        ({"lower": [np.nan], "upper": [1.0]}, "NaN"),
        ({"amplitude_fraction": 1.0}, r"amplitude_fraction must be in \(0, 1\), got 1"),
        ({"amplitude_fraction": 0.0}, r"amplitude_fraction must be in \(0, 1\)"),
        ({"base_frequency": -0.1}, "base_frequency must be > 0 Hz"),
        ({"n_harmonics": 0}, "n_harmonics must be ≥ 1"),
        ({"n_harmonics": 2.5}, "n_harmonics must be an integer"),
        ({"lower": [1e6], "upper": [1e6 + 1e-7]}, "joint 0 range is too narrow"),
    ],
)
def test_sum_of_sines_errors(kwargs, message):
    args = {"lower": [-1.0], "upper": [1.0], **kwargs}
    with pytest.raises(TrajectoryError, match=message):
        sum_of_sines(args.pop("lower"), args.pop("upper"), **args)


# ---------------------------------------------------------------------------------------------
# quintic and constant
# ---------------------------------------------------------------------------------------------
def test_quintic_boundary_conditions_exact():
    q0, q1, T = np.array([0.1, -0.7, 2.0]), np.array([0.3, 0.4, 2.0]), 1.7
    ref = quintic(q0, q1, T)
    for t, q in [(0.0, q0), (-1.0, q0), (T, q1), (T + 1e-9, q1), (100.0, q1)]:
        r, rd, rdd = ref(t)
        assert r.tolist() == q.tolist() and not rd.any() and not rdd.any()
        rv, rdv, rddv = ref.evaluate([t])
        assert rv[0].tolist() == q.tolist() and not rdv.any() and not rddv.any()
    # at rest the derivatives are +0.0, also for a falling joint (where d·0 would be −0.0)
    _, rdv, rddv = quintic([1.0, 0.0], [-1.0, 2.0], T).evaluate([-1.0, 0.0, T, 100.0])
    assert not (np.signbit(rdv).any() or np.signbit(rddv).any())
    # C² at the ends: the interior formula tends to the held values.
    for t, q in [(1e-9, q0), (T - 1e-9, q1)]:
        r, rd, rdd = ref(t)
        np.testing.assert_allclose(r, q, atol=1e-12)
        np.testing.assert_allclose(rd, 0.0, atol=1e-12)
        np.testing.assert_allclose(rdd, 0.0, atol=1e-6)
    # Midpoint: s(½) = ½, s'(½) = 30/16, s''(½) = 0.
    r, rd, rdd = ref(T / 2)
    np.testing.assert_allclose(r, (q0 + q1) / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rd, 1.875 * (q1 - q0) / T, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(rdd, 0.0, atol=1e-14)


def test_quintic_derivatives_and_errors(rng):
    ref = quintic([0.0, 1.0], [1.0, -2.0], 2.0)
    t = rng.uniform(0.01, 1.99, 200)
    _, rd, rdd = ref.evaluate(t)
    # |r'''| ≤ 60·3/T³ = 22.5 here: FD error ≤ 4e-10.
    np.testing.assert_allclose(rd, _central(lambda x: ref.evaluate(x)[0], t), atol=1e-8)
    np.testing.assert_allclose(rdd, _central(lambda x: ref.evaluate(x)[1], t), atol=1e-8)
    with pytest.raises(TrajectoryError, match=r"T must be a finite duration > 0 s, got 0"):
        quintic([0.0], [1.0], 0.0)
    with pytest.raises(TrajectoryError, match="quintic q1 has 1 entries, expected 2"):
        quintic([0.0, 1.0], [1.0], 1.0)
    with pytest.raises(TrajectoryError, match="must be finite"):
        quintic([np.inf], [1.0], 1.0)


def test_constant():
    ref = constant([0.5, -1.0])
    r, rd, rdd = ref.evaluate(np.linspace(-1.0, 10.0, 7))
    assert np.all(r == [0.5, -1.0]) and not rd.any() and not rdd.any()
    assert ref(3.0)[0].tolist() == [0.5, -1.0]
    with pytest.raises(TrajectoryError, match="must be finite"):
        constant([np.nan])


def test_reference_needs_signals():
    with pytest.raises(TrajectoryError, match="needs at least one joint signal"):
        Reference([], name="empty", description="")
    with pytest.raises(TrajectoryError, match="joint 0 signal is float, not a Signal"):
        Reference([1.0], name="bad", description="")


# ---------------------------------------------------------------------------------------------
# thesis_reference, thesis_default_letters
# ---------------------------------------------------------------------------------------------
def test_thesis_reference_letters():
    ref = thesis_reference("aBc")
    assert (ref.n, ref.name) == (3, "ABC")
    assert "5.7" in ref.description
    assert thesis_reference("GIAD").description.endswith("(eq. 5.9, 5.10, 5.7, 5.8)")
    assert thesis_reference("GH", as_printed=True).name == "GH(printed)"
    t = np.array([0.0, 0.3, 1.2])
    expected = np.array([[PRINTED[c](x) for c in "JAJ"] for x in t])
    np.testing.assert_allclose(thesis_reference("jaj").evaluate(t)[0], expected, atol=2e-15)
    with pytest.raises(UnknownNameError, match=r"unknown thesis signal 'K' \(known: A, B, C"):
        thesis_reference("AK")
    with pytest.raises(TrajectoryError, match="non-empty string"):
        thesis_reference("")
    with pytest.raises(UnknownNameError, match="unknown thesis signal 'Z'"):
        thesis_signal("Z")


def test_thesis_default_letters():
    assert thesis_default_letters("thesis_3dof") == "ABC"
    assert thesis_default_letters("thesis_2dof_payload") == "GH"
    assert thesis_default_letters("thesis_2dof_vertical") == "IJ"
    assert thesis_default_letters("urdf/thesis_2dof_vertical.urdf") == "IJ"
    assert thesis_default_letters(3) == "ABC" and thesis_default_letters(2) == "GH"
    with pytest.raises(TrajectoryError, match="no test signals for a 7-joint arm"):
        thesis_default_letters(7)
    with pytest.raises(UnknownNameError, match="did you mean 'thesis_3dof'"):
        thesis_default_letters("thesis_3dog")


# ---------------------------------------------------------------------------------------------
# make_reference and available_references
# ---------------------------------------------------------------------------------------------
LIMITS = {"lower": np.array([-2.0, -1.0, 0.0]), "upper": np.array([2.0, 3.0, 1.0])}


def test_make_reference_thesis_letters():
    t = np.linspace(0.0, 3.0, 31)
    for spec in ("ABC", "abc", "  AbC ", "ABC"):
        ref = make_reference(spec, 3, **LIMITS)
        assert ref.name == "ABC"
        assert np.array_equal(ref.evaluate(t)[0], thesis_reference("ABC").evaluate(t)[0])
    assert make_reference("gh", 2).name == "GH"


def test_make_reference_generic():
    t = np.linspace(0.0, 10.0, 101)
    ref = make_reference("sines", 3, **LIMITS, seed=4)
    want = sum_of_sines(LIMITS["lower"], LIMITS["upper"], seed=4)
    assert ref.name == "sines(seed=4)"
    assert np.array_equal(ref.evaluate(t)[0], want.evaluate(t)[0])
    ref = make_reference("Sines: harmonics=2 , FREQUENCY=0.5,fraction=0.3,seed=9", 3, **LIMITS)
    want = sum_of_sines(
        LIMITS["lower"],
        LIMITS["upper"],
        n_harmonics=2,
        base_frequency=0.5,
        amplitude_fraction=0.3,
        seed=9,
    )
    assert np.array_equal(ref.evaluate(t)[0], want.evaluate(t)[0])
    # Without limits: centre 0, half-range π.
    r = make_reference("sines:fraction=0.5", 2).evaluate(t)[0]
    assert np.abs(r).max() <= 0.5 * PI
    # quintic: centre → centre + offset·half-range.
    ref = make_reference("quintic:T=3", 3, **LIMITS)
    assert ref.name == "quintic(T=3)"
    assert ref(0.0)[0].tolist() == [0.0, 1.0, 0.5]
    np.testing.assert_allclose(ref(3.0)[0], [0.5, 1.5, 0.625], rtol=0, atol=1e-15)
    np.testing.assert_allclose(make_reference("quintic", 2)(2.0)[0], PI / 4, atol=1e-15)
    np.testing.assert_allclose(
        make_reference("quintic:offset=-0.5,t=1", 1)(1.0)[0], [-PI / 2], atol=1e-15
    )
    assert make_reference("constant", 3, **LIMITS)(5.0)[0].tolist() == [0.0, 1.0, 0.5]
    assert make_reference("constant:offset=0.5", 2)(5.0)[0].tolist() == [PI / 2, PI / 2]


@pytest.mark.parametrize(
    ("spec", "n", "kwargs", "error", "message"),
    [
        (
            "ABC",
            2,
            {},
            TrajectoryError,
            r"'ABC': 3 thesis letter\(s\) for a 2-joint arm; give exactly one letter per joint",
        ),
        ("GH", 3, {}, TrajectoryError, r"2 thesis letter\(s\) for a 3-joint arm"),
        ("ABK", 3, {}, UnknownNameError, r"unknown thesis signal 'K' \(known: A, B, C"),
        ("sine", 3, {}, UnknownNameError, r"unknown trajectory 'sine'; did you mean 'sines'"),
        ("spline:T=1", 3, {}, UnknownNameError, r"unknown trajectory 'spline'.*known: "),
        ("", 3, {}, TrajectoryError, "empty trajectory spec"),
        ("   ", 3, {}, TrajectoryError, "empty trajectory spec"),
        ("ABC:T=1", 3, {}, TrajectoryError, "thesis letters take no parameters"),
        (
            "sines:harmonics=x",
            3,
            {},
            TrajectoryError,
            "parameter 'harmonics' must be an integer, got 'x'",
        ),
        ("sines:harmonics=2.5", 3, {}, TrajectoryError, "must be an integer, got '2.5'"),
        (
            "sines:frequency=fast",
            3,
            {},
            TrajectoryError,
            "parameter 'frequency' must be a number, got 'fast'",
        ),
        ("sines:frequency=inf", 3, {}, TrajectoryError, "parameter 'frequency' must be finite"),
        (
            "sines:foo=1",
            3,
            {},
            TrajectoryError,
            r"unknown parameter 'foo' for 'sines' \(known: harmonics, frequency, fraction, seed\)",
        ),
        ("quintic:speed=1", 3, {}, TrajectoryError, r"\(known: T, offset\)"),
        ("sines:harmonics", 3, {}, TrajectoryError, "'harmonics' is not of the form key=value"),
        ("sines:seed=1,seed=2", 3, {}, TrajectoryError, "parameter 'seed' given twice"),
        ("sines:fraction=1.2", 3, {}, TrajectoryError, r"amplitude_fraction must be in \(0, 1\)"),
        ("sines:harmonics=0", 3, {}, TrajectoryError, "n_harmonics must be ≥ 1"),
        ("quintic:T=0", 3, {}, TrajectoryError, "T must be a finite duration > 0 s"),
        ("quintic:offset=1", 3, {}, TrajectoryError, r"offset must be in \(−1, 1\)"),
        ("constant:offset=-2", 3, {}, TrajectoryError, r"offset must be in \(−1, 1\)"),
        ("sines", 3, {"lower": [0.0, 0.0]}, TrajectoryError, "give both lower and upper"),
        (
            "sines",
            3,
            {"lower": [0, 0], "upper": [1, 1]},
            TrajectoryError,
            "lower limits has 2 entries, expected 3",
        ),
        ("sines", 0, {}, TrajectoryError, "number of joints n must be ≥ 1"),
    ],
)
def test_make_reference_errors(spec, n, kwargs, error, message):
    with pytest.raises(error, match=message) as info:
        make_reference(spec, n, **kwargs)
    text = str(info.value)
    assert "\n" not in text and isinstance(info.value, ThesisCtlError)
    assert isinstance(info.value, ValueError | KeyError)


def test_available_references_are_all_accepted():
    refs = available_references()
    assert {"sines", "quintic", "constant", *THESIS_LETTERS} <= set(refs)
    for name, description in refs.items():
        assert description and "\n" not in description
        n = len(name) if name in THESIS_LETTERS else 2
        ref = make_reference(name, n)
        assert ref.n == n and ref.description
        assert all(np.isfinite(a).all() for a in ref(0.7))
