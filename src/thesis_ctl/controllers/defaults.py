"""The thesis's printed gains (chapter 5): the ONE table of them, and its lookup.

Every law's defaults on a thesis arm come from here (:meth:`Controller.default_gains
<thesis_ctl.controllers.base.Controller.default_gains>` calls :func:`printed_gains`); on any
other arm a law uses its ``generic_gains``. Printed negative gains (e.g. K1 = diag[−65, −50, −25]
of section 5.2) are taken in absolute value: the analysis requires K = Kᵀ > 0 (errata C1 in
docs/thesis-errata.md). Gains the thesis does not print (e.g. the adaptation gain kg of Tables II
and IX) are our choice, marked ``# not printed``.

Entries are grouped by law family: the baselines of chapter 3 and 4, the proposed adaptive
laws (3.2.1–3.2.3), the proposed sliding-observer laws (4.2.1–4.2.4).
"""

from __future__ import annotations

from typing import Any

__all__ = ["PRINTED_GAINS", "printed_gains"]

#: (law id, thesis arm) → the gains printed in chapter 5. The arm is a bundled thesis arm id
#: ("thesis_3dof", "thesis_2dof_payload", "thesis_2dof_vertical"); the ``*_exact`` variants of an
#: arm share its entries.
PRINTED_GAINS: dict[tuple[str, str], dict[str, Any]] = {
    # ---------------------------------------------------------------- baselines
    # Section 5.2, Table II (3-DOF arm, signals A–F); first printed setting.
    ("whitcomb", "thesis_3dof"): {
        "K1": [65.0, 50.0, 25.0],
        "K2": [9.0, 8.0, 5.0],
        "eps0": 0.001,
        "kg": 1000.0,  # not printed: chosen so θ̂(0) = 0 errors are of the printed order
    },
    # Section 5.3, Table III (2-DOF payload arm, signals G–H): the settings of [7].
    ("berghuis", "thesis_2dof_payload"): {
        "K1": 75.0,
        "K2": 40.0,
        "lambda0": 0.5,
        "kg": 15.0,
    },
    # Section 5.9, Table IX (2-DOF vertical arm, signals I–J): "ε0 = 0.045, K1 = diag[10, 5],
    # K2 = diag[5, 1]".
    ("whitcomb", "thesis_2dof_vertical"): {
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "eps0": 0.045,
        "kg": 1.0e4,  # not printed: chosen so θ̂(0) = 0 errors are of the printed order
    },
    ("berghuis", "thesis_2dof_vertical"): {
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        # Table IX prints "ε0 = 0.045" beside Berghuis, which has no ε0. We keep [7]'s
        # λ0 = 0.5 (Table III): read as λ0 = 0.045 it would make Berghuis's law equal to
        # Whitcomb's to four digits, while the table prints 1.79 % against 5.12 %, and it makes
        # compensator case 2's V̇ indefinite (errata C6).
        "lambda0": 0.5,
        "kg": 1.0e4,  # not printed (as for Whitcomb on this arm)
    },
    # Section 5.5, Table V (2-DOF vertical arm, signals I–J): the printed design parameters,
    # used for both Canudas's case [10] and the proposed law. "λ1 = 0.001" is printed beside
    # Λ1 = diag[0.1, 0.1]; we take Λ1 as printed (see docs/thesis-errata.md).
    ("canudas_adaptive", "thesis_2dof_vertical"): {
        "K2": 200.0,
        "Lam": [10.0, 1.0],
        "Lam1": 0.1,
        "Lam2": 0.1,
        "Gamma1": 0.001,
        "Gamma2": 0.0,  # [10]'s observer (4.5b) has no Γ2 x̃1 term; Table V's Γ2 = 10 is for 4.14b
        "Gamma_inv": 17.0,
        "boundary_layer": 0.0,
        "M_lower": 0.0,  # not in the thesis: no projection of θ̂ (errata G8)
        "M_upper": 0.0,
        "sigma0": 1.0,
        "sigma1": 8.0,
        "sigma2": 8.0,
    },
    # Section 5.7, Table VII (2-DOF vertical arm, signals I–J).
    ("canudas_nonlinear", "thesis_2dof_vertical"): {
        "K1": 280.0,
        "K2": 5.0,
        "Lam1": 0.07,
        "Gamma1": 500.0,
        "Gamma2": 500.0,
        "Q": [35.0, 25.0],
        "boundary_layer": 0.0,
    },
    # ---------------------------------------------------------------- proposed adaptive laws
    # Section 5.2, Table II (3-DOF arm, signals A–F), first printed setting:
    # "ε0 = 0.001, K1 = diag[−65, −50, −25], K2 = diag[−9, −8, −5], K3 = diag[−0.001, −0.06,
    # −0.001]". The second printed setting is ε0 = 0.3, K3 = diag[0.2, 1.9, 0.2] (same K1, K2).
    ("accel", "thesis_3dof"): {
        "K1": [65.0, 50.0, 25.0],
        "K2": [9.0, 8.0, 5.0],
        "K3": [0.001, 0.06, 0.001],
        "eps0": 0.001,
        # not printed: Whitcomb's default on this arm, for a like-for-like comparison. No kg
        # makes the printed adaptation work from ½θ* (10…1000 scanned, errata C7).
        "kg": 1000.0,
    },
    # Section 5.9, Table IX (2-DOF vertical arm, signals I–J): "ε0 = 0.045, K1 = diag[10, 5],
    # K2 = diag[5, 1]" for Whitcomb and the proposed law of section 3.2.1.
    ("accel", "thesis_2dof_vertical"): {
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "K3": [0.001, 0.001],  # not printed: the smallest K3 of Table II's first setting
        "eps0": 0.045,
        "kg": 1.0e4,  # not printed: Whitcomb's default on this arm (errata C7)
    },
    # Section 5.3, Table III (2-DOF payload arm, signals G–H).
    ("compensator1", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "lambda01": 1.0,
        "K2": 25.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    ("compensator2", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "lambda01": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    ("compensator3", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    # Section 5.4, Table IV (2-DOF payload arm, signals G–H): "λ0 = 0.5, K1 = 75I, K2 = 40I,
    # kg = 12, σn = 5000I, M_M = 20, C_M = 5". g = 0 on this arm, so G_M = 0.
    ("bounded", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 12.0,
        "sigma": 5000.0,
        "M_M": 20.0,
        "C_M": 5.0,
        "G_M": 0.0,
        "boundary_layer": 0.05,  # not printed: see BoundedForm
    },
    # Section 5.9, Table IX (2-DOF vertical arm, signals I–J), settings column of the Berghuis
    # group: "ε0 = 0.045, K1 = diag[10, 5], K2 = diag[5, 1], σn = 9000I". ε0 belongs to
    # Whitcomb's law; the Berghuis group keeps λ0 = 0.5 of Table III (as Berghuis above,
    # errata C6); kg is not printed (1e4, as the baselines on this arm).
    ("compensator1", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "lambda01": 1.0,  # not printed for Table IX: Table III's
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("compensator2", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "lambda01": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("compensator3", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("bounded", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
        "M_M": 20.0,  # not printed for Table IX: Table IV's bounds (valid for this arm too)
        "C_M": 5.0,  # not printed for Table IX: Table IV's bound
        "G_M": 100.0,  # not printed: ‖g(q)‖ ≤ 9.81·√(9.24² + 1.13²) = 91.3 on this arm
        "boundary_layer": 0.05,  # not printed
    },
    # The bounded form as printed (`bounded_printed`, errata C11b): Table IV's settings (line
    # 1964; M_M and C_M have no role in the literal law) and Table IX's, as `bounded`.
    ("bounded_printed", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 12.0,
        "sigma": 5000.0,
    },
    ("bounded_printed", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    # ---------------------------------------------------------------- proposed observer laws
    # Section 5.5, Table V: "Λ1 = Λ2 = diag[0.1, 0.1]; Γ1 = diag[0.001, 0.001]; Γ2 = diag[10, 10];
    # K2 = diag[200, 200]; Γ⁻¹ = 17 I9; σ01 = 1, σ11 = 8, σ12 = 8; Λ = diag[10, 1]; λ1 = 0.001".
    # Λ1 as printed (λ1 = 0.001 conflicts with it; errata C4). Boundary layer: not printed (sgn).
    ("observer_uncertainty", "thesis_2dof_vertical"): {
        "K2": 200.0,
        "Lam": [10.0, 1.0],
        "Lam1": 0.1,
        "Lam2": 0.1,
        "Gamma1": 0.001,
        "Gamma2": 10.0,
        "Gamma_inv": 17.0,
        "sigma01": 1.0,
        "sigma11": 8.0,
        "sigma12": 8.0,
        "boundary_layer": 0.0,
        "M_lower": 0.0,  # not in the thesis: no projection of θ̂ (errata G8)
        "M_upper": 0.0,
    },
    # Section 5.6, Table VI: as Table V but "Γe = Γ2 = diag[10, 10]; K2 = diag[280, 280];
    # Γ⁻¹ = 17 I8" (eight parameters: the thesis regressor without J, see SubsetParameterization).
    ("observer_tracking", "thesis_2dof_vertical"): {
        "K2": 280.0,
        "Lam": [10.0, 1.0],
        "Lam1": 0.1,
        "Lam2": 0.1,
        "Gamma1": 0.001,
        "Gamma2": 10.0,
        "Gamma_e": 10.0,
        "Gamma_inv": 17.0,
        "sigma01": 1.0,
        "sigma11": 8.0,
        "sigma12": 8.0,
        "boundary_layer": 0.0,
        "M_lower": 0.0,  # not in the thesis: no projection of θ̂ (errata G8)
        "M_upper": 0.0,
    },
    # Section 5.7, Table VII: "Λ1 = diag[0.07, 0.07]; Γ1 = Γ2 = diag[500, 500]; Q = diag[35, 25];
    # Γe1 = Γe2 = diag[5, 5]; K1 = diag[280, 280]; K2 = diag[5, 5]; σ = 23; L1 = diag[0.05, 0.05];
    # ξ0 = ξ1 = ξ2 = 0.05".
    ("observer_extended", "thesis_2dof_vertical"): {
        "K1": 280.0,
        "K2": 5.0,
        "Lam1": 0.07,
        "Gamma1": 500.0,
        "Gamma2": 500.0,
        "Q": [35.0, 25.0],
        "Gamma_e1": 5.0,
        "Gamma_e2": 5.0,
        "sigma": 23.0,
        "L1": 0.05,
        "xi0": 0.05,
        "xi1": 0.05,
        "xi2": 0.05,
        "boundary_layer": 0.0,
    },
    # Section 5.8, Table VIII: "Λ1 = diag[0.07, 0.07]; Γ1 = diag[500, 500]; Γ2 = diag[100, 100];
    # Ω = diag[35, 25] (read Q); Γe1 = Γe2 = diag[5, 5]; K1 = diag[580, 580]; K2 = diag[5, 5];
    # σ = 23; L1 = diag[0.05, 0.05]; L2 = diag[0.001, 0.001]; ξ0 = ξ1 = ξ2 = 0.05;
    # τd = 0.05(cos 2t + cos 3t)".
    ("observer_signsign", "thesis_2dof_vertical"): {
        "K1": 580.0,
        "K2": 5.0,
        "Lam1": 0.07,
        "Gamma1": 500.0,
        "Gamma2": 100.0,
        "Q": [35.0, 25.0],
        "Gamma_e1": 5.0,
        "Gamma_e2": 5.0,
        "sigma": 23.0,
        "L1": 0.05,
        "L2": 0.001,
        "xi0": 0.05,
        "xi1": 0.05,
        "xi2": 0.05,
        "tau_d": 0.05,
        "boundary_layer": 0.0,
    },
}


def printed_gains(law_id: str, thesis_arm: str | None) -> dict[str, Any]:
    """The gains chapter 5 prints for law ``law_id`` on ``thesis_arm`` (a copy), or {}.

    Parameters
    ----------
    law_id
        A law id (a variant that shares its parent's gains passes the parent's, see
        ``Controller.gains_id``).
    thesis_arm
        The bundled thesis arm id (``Robot.thesis_arm``); an ``_exact`` variant looks up the
        entries of its arm. None (any other arm) gives {}.
    """
    if thesis_arm is None:
        return {}
    return dict(PRINTED_GAINS.get((law_id, thesis_arm.removesuffix("_exact")), {}))
