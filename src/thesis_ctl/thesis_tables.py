"""The thesis's printed Tables II–IX, transcribed from the seed text, and the claims they make.

This module holds the *printed* numbers only (reference data, with the lines they come from);
every measured number comes from a simulation run by :mod:`thesis_ctl.reproduce`. Each table
lists its runs (which law, arm, signals, θ̂(0)), its printed cells
(run, metric, joint → value) and its claims ("proposed beats baseline on joint i for metric m").

Metric keys are those of :func:`thesis_ctl.metrics.thesis_metrics`: ``tracking_error_pct``,
``velocity_error``, ``observation_error_pct``, ``velocity_observation_error``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "DT",
    "DURATION",
    "EXPECTED_DIVERGENCES",
    "METRIC_NAMES",
    "NOTES",
    "NOT_VARIED",
    "TABLES",
    "UNPRINTED",
    "Claim",
    "PrintedRun",
    "TableSpec",
    "Unprinted",
    "value",
]

TRACK = "tracking_error_pct"
VEL = "velocity_error"
OBS = "observation_error_pct"
VOBS = "velocity_observation_error"


def value(printed: str) -> float:
    """The number a printed string stands for (``"5.1231"`` → 5.1231)."""
    return float(printed)


@dataclass(frozen=True)
class PrintedRun:
    """One simulation behind a table column group.

    Attributes
    ----------
    key
        Unique within the table, e.g. ``"cosine/zero/whitcomb"``.
    label
        The table's own column or row name, e.g. ``"Whitcomb's case"``.
    law, robot, letters, theta0
        What is simulated.
    printed
        metric → per-joint printed values, as the strings the thesis prints (``"5.1231"``,
        ``"110.00"``): the report shows them verbatim; :func:`value` turns one into a float.
    gains
        Overrides of the law's defaults that this table prints (e.g. Table IX's shared settings).
    setting
        Name of the printed gain setting this run uses (for the report).
    """

    key: str
    label: str
    law: str
    robot: str
    letters: str
    theta0: str
    printed: dict[str, tuple[str, ...]]
    gains: dict[str, Any] = field(default_factory=dict)
    setting: str = ""


@dataclass(frozen=True)
class Claim:
    """ "``better`` has a smaller ``metric`` than ``worse`` on ``joint``" (0-based joints; None
    means every joint), as the table's text asserts. ``table`` of ``worse`` may be another
    table (e.g. Table IV compares with Table III's Berghuis column)."""

    text: str
    metric: str
    better: str
    worse: str
    joint: int | None = None
    worse_table: str | None = None


@dataclass(frozen=True)
class TableSpec:
    id: str
    title: str
    section: str
    lines: str
    runs: tuple[PrintedRun, ...]
    claims: tuple[Claim, ...]
    text_claim: str
    notes: str = ""


def _claims_all(metrics, better, worse, label_b, label_w, worse_table=None, joints=(0, 1)):
    out = []
    for m in metrics:
        for j in joints:
            out.append(
                Claim(
                    f"{label_b} < {label_w}: {m}, joint {j + 1}", m, better, worse, j, worse_table
                )
            )
    return tuple(out)


# ----------------------------------------------------------------------------- Table II
# Section 5.2, lines 1546–1560: 3-DOF arm, Whitcomb [84] vs the acceleration law, signals A–C
# (cosine) and D–F (exponential), θ̂(0) = 0 and ½θ*. Two gain settings are printed (line 1536):
# we read the first for the cosine signals and the second for the exponential ones.
_II = []
_II_PRINTED: dict[tuple[str, str], dict[str, dict[str, tuple[str, ...]]]] = {
    # (signal, theta0): {law: {metric: values}}
    ("cosine", "zero"): {
        "whitcomb": {TRACK: ("0.5421", "0.8536", "0.2625"), VEL: ("0.1758", "0.1621", "0.2739")},
        "accel": {TRACK: ("0.4238", "0.2921", "0.2252"), VEL: ("0.1059", "0.1389", "0.1532")},
    },
    ("cosine", "half"): {
        "whitcomb": {TRACK: ("1.2010", "0.8525", "0.6754"), VEL: ("0.4182", "0.1852", "0.2218")},
        "accel": {TRACK: ("0.4421", "0.7649", "0.4558"), VEL: ("0.0853", "0.1652", "0.2025")},
    },
    ("exponential", "zero"): {
        "whitcomb": {TRACK: ("1.9121", "0.6989", "0.8995"), VEL: ("0.0652", "0.0295", "0.0713")},
        "accel": {TRACK: ("0.5012", "0.1105", "0.9115"), VEL: ("0.0031", "0.0009", "0.0052")},
    },
    ("exponential", "half"): {
        "whitcomb": {TRACK: ("1.8992", "0.3821", "0.4231"), VEL: ("0.0341", "0.0272", "0.0523")},
        "accel": {TRACK: ("1.7539", "0.3415", "0.3828"), VEL: ("0.0336", "0.0270", "0.0476")},
    },
}
_II_SETTINGS = {
    "cosine": (
        "ε₀ = 0.001, K1 = diag[65, 50, 25], K2 = diag[9, 8, 5], K3 = diag[0.001, 0.06, "
        "0.001] (first printed setting)",
        {"eps0": 0.001, "K1": [65.0, 50.0, 25.0], "K2": [9.0, 8.0, 5.0]},
        {"K3": [0.001, 0.06, 0.001]},
    ),
    "exponential": (
        "ε₀ = 0.3, K1 = diag[65, 50, 25], K2 = diag[9, 8, 5], K3 = diag[0.2, 1.9, "
        "0.2] (second printed setting)",
        {"eps0": 0.3, "K1": [65.0, 50.0, 25.0], "K2": [9.0, 8.0, 5.0]},
        {"K3": [0.2, 1.9, 0.2]},
    ),
}
_II_CLAIMS = []
for (signal, th0), laws in _II_PRINTED.items():
    letters = "ABC" if signal == "cosine" else "DEF"
    setting, shared, accel_only = _II_SETTINGS[signal]
    for law, printed in laws.items():
        gains = dict(shared, **(accel_only if law == "accel" else {}))
        _II.append(
            PrintedRun(
                f"{signal}/{th0}/{law}",
                "Whitcomb's case" if law == "whitcomb" else "Proposed case",
                law,
                "thesis_3dof",
                letters,
                th0,
                printed,
                gains,
                setting,
            )
        )
        if law == "accel":  # the adaptation exactly as printed (3.6), beside our `accel`
            _II.append(
                PrintedRun(
                    f"{signal}/{th0}/accel_printed",
                    "Proposed case, adaptation 3.6 as printed",
                    "accel_printed",
                    "thesis_3dof",
                    letters,
                    th0,
                    printed,
                    gains,
                    setting,
                )
            )
    _II_CLAIMS += list(
        _claims_all(
            (TRACK, VEL),
            f"{signal}/{th0}/accel",
            f"{signal}/{th0}/whitcomb",
            f"proposed ({signal}, θ̂(0)={th0})",
            "Whitcomb",
            joints=(0, 1, 2),
        )
    )

# ----------------------------------------------------------------------------- Table III
# Section 5.3, lines 1834–1840: 2-DOF payload arm, signals G–H; Berghuis [7] and cases 1–3.
_III = (
    PrintedRun(
        "berghuis",
        "Berghuis case [7]",
        "berghuis",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.7132", "0.7484"), VEL: ("0.4232", "0.5251")},
    ),
    PrintedRun(
        "case1",
        "Proposed case-1",
        "compensator1",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.6250", "0.6521"), VEL: ("0.3952", "0.3946")},
    ),
    PrintedRun(
        "case2",
        "Proposed case-2",
        "compensator2",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.3235", "0.5473"), VEL: ("0.4175", "0.3879")},
    ),
    PrintedRun(
        "case3",
        "Proposed case-3",
        "compensator3",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.6310", "0.5488"), VEL: ("0.3681", "0.4190")},
    ),
)
_III_CLAIMS = sum(
    (
        _claims_all((TRACK,), c, "berghuis", f"case {c[-1]}", "Berghuis")
        for c in ("case1", "case2", "case3")
    ),
    (),
)

# ----------------------------------------------------------------------------- Table IV
_IV = (
    PrintedRun(
        "bounded",
        "Proposed case",
        "bounded",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.4225", "0.2251"), VEL: ("0.4228", "0.1326")},
    ),
    PrintedRun(  # the law exactly as printed (3.39–3.40, 5.15), beside our `bounded`
        "bounded_printed",
        "Proposed case, 3.39–3.40 with 5.15's W as printed",
        "bounded_printed",
        "thesis_2dof_payload",
        "GH",
        "zero",
        {TRACK: ("0.4225", "0.2251"), VEL: ("0.4228", "0.1326")},
    ),
)
_IV_CLAIMS = _claims_all(
    (TRACK, VEL), "bounded", "berghuis", "bounded form", "Berghuis (Table III)", worse_table="III"
)

# ----------------------------------------------------------------------------- Table V
_V = (
    PrintedRun(
        "canudas",
        "Canudas's case [10]",
        "canudas_adaptive",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {
            TRACK: ("5.600", "3.00"),
            OBS: ("93.1", "108.5"),
            VEL: ("0.0432", "0.1825"),
            VOBS: ("0.2565", "0.2118"),
        },
    ),
    PrintedRun(
        "proposed",
        "Proposed case",
        "observer_uncertainty",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {
            TRACK: ("4.200", "1.43"),
            OBS: ("93.1", "108.5"),
            VEL: ("0.0302", "0.0296"),
            VOBS: ("0.1056", "0.1554"),
        },
    ),
)
_V_CLAIMS = _claims_all((TRACK, VEL, VOBS), "proposed", "canudas", "proposed", "Canudas [10]")

# ----------------------------------------------------------------------------- Table VI
_VI = (
    PrintedRun(
        "proposed",
        "Proposed case (tracking error based)",
        "observer_tracking",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {
            TRACK: ("3.5", "1.26"),
            OBS: ("110.00", "145.2"),
            VEL: ("0.0177", "0.0412"),
            VOBS: ("0.0294", "0.0425"),
        },
    ),
)
_VI_CLAIMS = _claims_all(
    (TRACK, VOBS),
    "proposed",
    "canudas",
    "tracking-error observer",
    "Canudas [10] (Table V)",
    worse_table="V",
)

# ----------------------------------------------------------------------------- Table VII
_VII = (
    PrintedRun(
        "canudas",
        "Canudas's case [8]",
        "canudas_nonlinear",
        "thesis_2dof_vertical",
        "IJ",
        "true",
        {
            TRACK: ("1.2", "1.63"),
            OBS: ("3.2", "4.8"),
            VEL: ("0.0075", "0.0252"),
            VOBS: ("0.1675", "0.730"),
        },
    ),
    PrintedRun(
        "proposed",
        "Proposed case",
        "observer_extended",
        "thesis_2dof_vertical",
        "IJ",
        "true",
        {
            TRACK: ("0.22", "0.14"),
            OBS: ("0.55", "1.03"),
            VEL: ("0.0042", "0.0047"),
            VOBS: ("0.0142", "0.0125"),
        },
    ),
)
_VII_CLAIMS = _claims_all(
    (TRACK, OBS, VEL, VOBS), "proposed", "canudas", "extended observer", "Canudas [8]"
)

# ----------------------------------------------------------------------------- Table VIII
_VIII = (
    PrintedRun(
        "proposed",
        "Proposed case (sign-sign)",
        "observer_signsign",
        "thesis_2dof_vertical",
        "IJ",
        "true",
        {
            TRACK: ("0.12", "0.026"),
            OBS: ("0.55", "1.03"),
            VEL: ("0.0026", "0.0042"),
            VOBS: ("0.0122", "0.0106"),
        },
    ),
)
_VIII_CLAIMS = _claims_all(
    (TRACK, VEL, VOBS),
    "proposed",
    "proposed",
    "sign-sign observer",
    "extended observer (Table VII)",
    worse_table="VII",
)

# ----------------------------------------------------------------------------- Table IX
# Section 5.9, lines 2361–2376: every model-based law on the vertical arm, signals I–J. The
# settings column prints ε₀ = 0.045, K1 = diag[10, 5], K2 = diag[5, 1], σ_n = 9000 once for the
# table; we apply each to the laws that have that gain.
_IX_SHARED = {"K1": [10.0, 5.0], "K2": [5.0, 1.0]}
_IX = (
    PrintedRun(
        "whitcomb",
        "Whitcomb case",
        "whitcomb",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("5.1231", "3.8230"), VEL: ("0.0323", "0.0852")},
        dict(_IX_SHARED, eps0=0.045),
    ),
    PrintedRun(
        "accel",
        "Proposed controller Section 3.2.1",
        "accel",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("1.267", "0.3221"), VEL: ("0.0068", "0.0168")},
        dict(_IX_SHARED, eps0=0.045),
    ),
    PrintedRun(
        "accel_printed",
        "Proposed controller Section 3.2.1, adaptation 3.6 as printed",
        "accel_printed",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("1.267", "0.3221"), VEL: ("0.0068", "0.0168")},
        dict(_IX_SHARED, eps0=0.045),
    ),
    PrintedRun(
        "berghuis",
        "Berghuis case",
        "berghuis",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("1.7921", "1.5310"), VEL: ("0.0452", "0.0410")},
        dict(_IX_SHARED),
    ),
    PrintedRun(
        "case1",
        "Proposed case-1 Section 3.2.2",
        "compensator1",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("0.3201", "0.5001"), VEL: ("0.0034", "0.0082")},
        {"K2": [5.0, 1.0]},
    ),
    PrintedRun(
        "case2",
        "Proposed case-2",
        "compensator2",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("0.1825", "0.2598"), VEL: ("0.0032", "0.0073")},
        dict(_IX_SHARED),
    ),
    PrintedRun(
        "case3",
        "Proposed case-3",
        "compensator3",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("0.4253", "0.6528"), VEL: ("0.0049", "0.0123")},
        dict(_IX_SHARED),
    ),
    PrintedRun(
        "bounded",
        "proposed bounded form (Section 3.2.3)",
        "bounded",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("0.1320", "0.2139"), VEL: ("0.0092", "0.0132")},
        dict(_IX_SHARED),
    ),
    PrintedRun(
        "bounded_printed",
        "proposed bounded form (Section 3.2.3), 3.39–3.40 with 5.15's W as printed",
        "bounded_printed",
        "thesis_2dof_vertical",
        "IJ",
        "zero",
        {TRACK: ("0.1320", "0.2139"), VEL: ("0.0092", "0.0132")},
        dict(_IX_SHARED),
    ),
)
_IX_CLAIMS = (
    _claims_all((TRACK, VEL), "accel", "whitcomb", "acceleration law", "Whitcomb")
    + sum(
        (
            _claims_all((TRACK, VEL), c, "berghuis", c.replace("case", "case "), "Berghuis")
            for c in ("case1", "case2", "case3", "bounded")
        ),
        (),
    )
    + _claims_all(
        (TRACK,),
        "whitcomb",
        "canudas",
        "model-based (Whitcomb)",
        "Canudas [10] (Table V)",
        worse_table="V",
    )
)

TABLES: dict[str, TableSpec] = {
    "II": TableSpec(
        "II",
        "Maximum errors for Whitcomb's case and proposed case",
        "5.2",
        "1546–1560",
        tuple(_II),
        tuple(_II_CLAIMS),
        "It is clear that the maximum error for each joint is less for proposed case "
        "in comparison to [84].",
    ),
    "III": TableSpec(
        "III",
        "Maximum errors for Berghuis case and three proposed cases",
        "5.3",
        "1834–1840",
        _III,
        _III_CLAIMS,
        "The tracking performance of the proposed cases are better in comparison to [7].",
    ),
    "IV": TableSpec(
        "IV",
        "Maximum errors for bounded form of controller structure",
        "5.4",
        "1968–1975",
        _IV,
        _IV_CLAIMS,
        "The tracking performance of proposed case are drastically reduced in "
        "comparison to Berghuis case [7].",
    ),
    "V": TableSpec(
        "V",
        "Maximum errors for Canudas case [10] and proposed case",
        "5.5",
        "2112–2120",
        _V,
        _V_CLAIMS,
        "Drastic reduction, especially, in tracking error and velocity error "
        "appeared in comparison to [10].",
    ),
    "VI": TableSpec(
        "VI",
        "Maximum errors for proposed case (tracking error based sliding observer)",
        "5.6",
        "2138–2148",
        _VI,
        _VI_CLAIMS,
        "... one can take the improved performance in comparison to [10].",
    ),
    "VII": TableSpec(
        "VII",
        "Maximum errors for Canudas case [8] and proposed case",
        "5.7",
        "2203–2212",
        _VII,
        _VII_CLAIMS,
        "The proposed case gives significant improvements with respect to various "
        "error response in comparison to [8].",
    ),
    "VIII": TableSpec(
        "VIII",
        "Maximum errors for proposed case (sign-sign function based sliding observer)",
        "5.8",
        "2304–2313",
        _VIII,
        _VIII_CLAIMS,
        "Clearly, Table-VIII indicates the better performance of the proposed "
        "scheme regarding various error response with compared to previous "
        "results.",
    ),
    "IX": TableSpec(
        "IX",
        "Maximum errors for model-based adaptive controller",
        "5.9",
        "2361–2376",
        _IX,
        _IX_CLAIMS,
        "... the tracking performance of model-based controller structure is better "
        "than that of [10].",
    ),
}


# ----------------------------------------------------------------------------- unprinted settings
@dataclass(frozen=True)
class Unprinted:
    """A setting a table depends on that the thesis does not print, or prints ambiguously.

    The reproduction's main columns use the ``default`` reading (printed values wherever the
    thesis prints one); ``thesis-ctl reproduce --bands`` runs every combination of a table's
    grids and reports, per cell, the band [min, max] of the measured number.

    Attributes
    ----------
    name
        Short name; settings of the same name in two tables are one reading (e.g. Tables III
        and IV share the payload mass).
    reason
        Why it is unprinted or ambiguous (with thesis lines) and why these values.
    target
        What a value changes: ``"gains"`` (a dict of gains, applied to the laws that have
        them), ``"gains_by_signal"`` (signal letters → gains), ``"theta0"``, ``"payload"``
        (plant payload mass in kg at the ``payload`` link).
    grid
        (label, value) pairs; the value ``None`` is the default reading (no override).
    laws
        The law ids it applies to.
    """

    name: str
    reason: str
    target: str
    grid: tuple[tuple[str, Any], ...]
    laws: tuple[str, ...]

    def applies(self, law: str) -> bool:
        return law in self.laws

    @property
    def default(self) -> str:
        """Label of the default reading."""
        return next(label for label, v in self.grid if v is None)


_II_LAWS = ("whitcomb", "accel", "accel_printed")
_BERGHUIS_GROUP = (
    "berghuis",
    "compensator1",
    "compensator2",
    "compensator3",
    "bounded",
    "bounded_printed",
)
_III_IV_LAWS = _BERGHUIS_GROUP
_MP = Unprinted(
    "m_p",
    "The payload mass of the simulations is not printed (section 5.3, lines 1780–1782; eq. 5.5, "
    "lines 1426–1441, gives the arm with m_p as a symbol); 0.5 kg is our reading (eq. 5.6 is "
    "5.5 with m_p = 0.5, errata A3); ½× and 2× bracket it.",
    "payload",
    (("0.5 kg (default)", None), ("0.25 kg", 0.25), ("1.0 kg", 1.0)),
    _III_IV_LAWS,
)
_TH0 = Unprinted(
    "θ̂(0)",
    "Sections 5.3–5.4 print no initial estimate (Table II, line 1539, prints two: 0 and ½θ*); "
    "we use θ̂(0) = 0 and try ½θ*.",
    "theta0",
    (("0 (default)", None), ("½θ*", "half")),
    _III_IV_LAWS,
)
_IX_KG = Unprinted(
    "k_g",
    "Table IX (lines 2361–2376) prints no adaptation gain; 10⁴ is ours (errata C6); a decade "
    "either side.",
    "gains",
    (("10⁴ (default)", None), ("10³", {"kg": 1.0e3}), ("10⁵", {"kg": 1.0e5})),
    ("whitcomb", "accel", "accel_printed", *_BERGHUIS_GROUP),
)

_LAM1 = Unprinted(
    "Λ1",
    "Sections 5.5–5.6 print both Λ1 = diag[0.1, 0.1] and λ1 = 0.001 (lines 2015, 2019, 2130, "
    "2134), which the analysis "
    "(Λ1 = λ1 I) makes one number (errata C4); we take 0.1 and try 0.001.",
    "gains",
    (("0.1 (default)", None), ("0.001", {"Lam1": 0.001})),
    ("canudas_adaptive", "observer_uncertainty", "observer_tracking"),
)

#: table id → its unprinted or ambiguous settings (``thesis-ctl reproduce --bands``).
UNPRINTED: dict[str, tuple[Unprinted, ...]] = {
    "II": (
        Unprinted(
            "k_g",
            "Section 5.2 prints ε₀, K1, K2, K3 (lines 1536–1538) but no adaptation gain; 1000 "
            "is ours (errata C6); a decade either side.",
            "gains",
            (("1000 (default)", None), ("100", {"kg": 100.0}), ("10⁴", {"kg": 1.0e4})),
            _II_LAWS,
        ),
        Unprinted(
            "setting ↔ signal",
            "Two gain settings are printed (lines 1537–1538) without saying which belongs to "
            "which signal; we read the first for A–C and the second for D–F, and try the "
            "swap.",
            "gains_by_signal",
            (
                ("1st → A–C, 2nd → D–F (default)", None),
                (
                    "2nd → A–C, 1st → D–F",
                    {
                        "ABC": {**_II_SETTINGS["exponential"][1], **_II_SETTINGS["exponential"][2]},
                        "DEF": {**_II_SETTINGS["cosine"][1], **_II_SETTINGS["cosine"][2]},
                    },
                ),
            ),
            _II_LAWS,
        ),
    ),
    "III": (_MP, _TH0),
    "IV": (
        _MP,
        _TH0,
        Unprinted(
            "δ",
            "The boundary layer of our adaptive-bounding reading of `bounded` (errata C11) is "
            "ours, not the thesis's; 0.05 is the default, 0.01 and 0.2 bracket it.",
            "gains",
            (
                ("0.05 (default)", None),
                ("0.01", {"boundary_layer": 0.01}),
                ("0.2", {"boundary_layer": 0.2}),
            ),
            ("bounded",),
        ),
    ),
    "V": (_LAM1,),
    "VI": (_LAM1,),
    "VII": (),
    "VIII": (),
    "IX": (
        _IX_KG,
        Unprinted(
            'λ₀ ("ε₀ = 0.045")',
            'Table IX prints "ε₀ = 0.045" in the set-value column of the Whitcomb row and '
            "again of the Berghuis row (lines 2367, 2369); Berghuis's law has no ε₀. We keep "
            "λ₀ = 0.5 (the value section 5.3 prints for the proposed cases, lines 1794–1802) "
            "for the Berghuis group, and try λ₀ = 0.045.",
            "gains",
            (("0.5 (default)", None), ("0.045", {"lambda0": 0.045})),
            _BERGHUIS_GROUP,
        ),
        Unprinted(
            "K3",
            "Table IX prints no K3 for the law of section 3.2.1; 0.001 is ours (the smallest of "
            "Table II's first setting, line 1537); we try 0.06, that setting's largest.",
            "gains",
            (("0.001 (default)", None), ("0.06", {"K3": [0.06, 0.06]})),
            ("accel", "accel_printed"),
        ),
        Unprinted(
            "λ₀₁",
            "Table IX prints no λ₀₁ for case 1; 1.0 is Table III's (line 1794); we try 0.5, "
            "Table III's case-2 value (line 1798).",
            "gains",
            (("1.0 (default)", None), ("0.5", {"lambda01": 0.5})),
            ("compensator1",),
        ),
    ),
}

#: settings the thesis does not print that the bands do not vary (each with the reason).
NOT_VARIED: dict[str, str] = {
    "observer start x̂1(0), x̂2(0) (Tables V–VIII)": "The thesis states x̂1(0) = x1(0) "
    "(section 4.2.1, line 1034) and prints no x̂2(0); we start x̂2 at ṙ(0). The printed "
    "93–145 % position-observation errors of Tables V–VI (lines 2118, 2145) cannot come from "
    "that start (x̃1(0) = 0); they are of the order of the 100 % that x̂1(0) = 0 would give "
    "(r(0) = max|r| for signals I and J, eq. 5.10, lines 1494–1496). The laws have no option "
    "for another start yet, so the bands do not vary it.",
    "simulation length (every table)": "Not printed; :data:`DURATION` "
    "states ours. The maxima are taken over the whole run, so a longer run can only raise "
    "them; not varied, to keep --bands affordable.",
}


# ----------------------------------------------------------------- settings and prose of the
# reproduction (what the report says beside each table; used by thesis_ctl.reproduce)
#: Simulated time per table (s): signals A–C have a 1 s period and D–F settle within 2 s; G–H
#: reach their final value at 1.5 s; I and J have periods 6.67 s and 2.86 s.
DURATION = {
    "II": 3.0,
    "III": 3.0,
    "IV": 3.0,
    "V": 10.0,
    "VI": 10.0,
    "VII": 10.0,
    "VIII": 10.0,
    "IX": 10.0,
}

#: Step per table (s); every run is repeated at dt/2. The sliding-observer adaptive laws of
#: Tables V–VI need a small step: with Table V's gains the observer's +K2·S′ coupling (K2 = 200)
#: is cancelled only by the sliding mode's equivalent control, which a 1 ms step does not
#: resolve (the run diverges; see tests/test_baselines.py).
DT = {
    "II": 1e-3,
    "III": 1e-3,
    "IV": 1e-3,
    "V": 2.5e-4,
    "VI": 2.5e-4,
    "VII": 1e-3,
    "VIII": 1e-3,
    "IX": 1e-3,
}

METRIC_NAMES = {
    "tracking_error_pct": "Tracking error (%)",
    "velocity_error": "Velocity error (rad/s)",
    "observation_error_pct": "Observation error, position (%)",
    "velocity_observation_error": "Velocity observation error (rad/s)",
}

#: Explanations we can give for differences between print and measurement, per table.
NOTES = {
    "II": "Why print and measurement differ: k_g is not printed (we use 1000, the law's default "
    "on this arm) and the errors scale with it; which printed gain setting belongs to which "
    "signal is not stated (we use the first for the cosine, the second for the exponential "
    "signals). `accel` adapts as its Lyapunov function requires (errata C7): with the printed "
    "K3 (≤ 0.06, against M of order 100) it is Whitcomb's law plus a tiny K3(r̈ − q̈), so its "
    "numbers are Whitcomb's within a fraction of a percent — the printed improvement cannot come "
    "from K3 this small. `accel_printed` is the printed adaptation 3.6: from θ̂(0) = 0 it never "
    "adapts (M̂ = 0 makes P = 0), from ½θ* it diverges on the cosine signals. The printed table "
    "contradicts its own claim on joint 3 of the exponential signal with θ̂(0) = 0.",
    "III": "Why print and measurement differ: the simulations' payload mass and initial estimate "
    "are not printed (we use m_p = 0.5 kg and θ̂(0) = 0); our URDF deviates from the printed M "
    "(errata A2: const(M12) −0.047, M22 +0.093, since no serial chain has const(M12) > M22); "
    "signal G's rise constant is corrected (errata D2). G's velocity jumps by 0.42 rad/s at "
    "t = 0.4 s: that jump is the joint-1 velocity error of every law, printed and measured "
    "alike, and it dominates our tracking errors. The estimated payload (figure) need not "
    "approach m_p: in this parameterization m_p is not identifiable (crosscheck: rank 4 of 5); "
    "the payload study below estimates it where it is.",
    "IV": "`bounded` is the adaptive-bounding reading consistent with A3 (bounds per joint, "
    "errata C11), not the printed law; `bounded_printed` is the print taken literally (5.15's "
    "W, 7 estimates, θ̂' = −k_g WᵀS, errata C11b), shown beside it with the same printed "
    "numbers. Berghuis (Table III) is the comparison.",
    "V": "The sliding-observer adaptive laws need a small step with the printed gains (at 1 ms "
    "they diverge, errata C14) and chatter at the step scale, so their maxima change with dt "
    "(step-size column). The printed position-observation errors (93–108 % of the input) mean "
    "the thesis's observer never reached its sliding patch; ours does (x̃1 ≈ 0). With the same "
    "gains the two laws differ only by r̈ feed-forward and the uncertainty bound, and their "
    "numbers come out close: the printed improvement is not reproduced.",
    "VI": "As Table V. The comparison is with Table V's Canudas [10] column.",
    "VII": "The model is known (as the text says); the observers start at the measured position "
    "and at ṙ(0), and e(0) = 0. Then e = x̃ = 0 is an invariant state of [8]'s law, which tracks "
    "exactly (rounding-level numbers), while the extended observer feeds r̈ forward on top of "
    "the model's prediction (r̈ counted twice, errata C16), so e = x̃ = 0 is not an equilibrium "
    "of it. The initial observer error behind the printed [8] column is not stated.",
    "VIII": "τ_d = 0.05 (cos 2t + cos 3t) as printed, subtracted by the control law (4.71) from "
    "an undisturbed plant (errata C17: the only reading consistent with 4.71–4.76b and A7). "
    "The comparison is with Table VII's proposed column.",
    "IX": "The settings column prints ε₀ = 0.045, K1 = diag[10, 5], K2 = diag[5, 1], σ_n = 9000 "
    "once for the table; each is applied to the laws that have that gain; ε₀ is Whitcomb's, the "
    "Berghuis group keeps λ₀ = 0.5 (errata C6). k_g is not printed (10⁴). With these weak "
    "gains (K1 = diag[10, 5] against gravity torques of order 80 N·m) the errors are set by "
    "how fast θ̂ learns gravity; `accel` equals Whitcomb (K3 not printed: 0.001) and "
    "`accel_printed` never adapts from θ̂(0) = 0; case 2's V̇ is indefinite with K2 = diag[5, "
    "1] (errata C9, C12). `bounded_printed` (errata C11b) has no gravity column in 5.15's W, "
    "so on this vertical arm only the PD terms and the adaptation of M and C entries act.",
}


#: Runs that diverge because the printed text they implement does (table, run key) → why.
#: Only these count as expected: any other run that does not finish cleanly is a failure
#: (``thesis-ctl reproduce`` exits 3).
EXPECTED_DIVERGENCES = {
    ("II", "cosine/half/accel_printed"): "the printed adaptation 3.6 diverges from θ̂(0) = ½θ* "
    "on the cosine signals (its V̇ tacitly sets M̂ = M; errata C7)",
}
