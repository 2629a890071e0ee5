"""Every registered law on four arms, every recorded array saved: to compare two source trees.

    PYTHONPATH=TREE_A/src python scripts/loop_identity.py run a.npz
    PYTHONPATH=TREE_B/src python scripts/loop_identity.py run b.npz
    python scripts/loop_identity.py compare a.npz b.npz

The grid: every law × {thesis_2dof_vertical, thesis_3dof, ur5, panda} × {continuous, sampled at
1 ms, velocity noise σ = 0.02} (and Euler and a constant disturbance for four laws) × {auto, base}
parameterization for adaptive laws, 0.2 s each (0.1 s for canudas_adaptive on the Panda). A run
that raises is stored as its error. ``compare`` requires the same keys and every array equal
(``np.array_equal``): used to check the compiled loop against the committed Python loop.
"""

from __future__ import annotations

import collections
import sys
import warnings

import numpy as np

FIELDS = ("t", "q", "v", "a", "r", "rd", "rdd", "tau", "tau_d", "q_meas", "v_meas", "z")
ARMS = ("thesis_2dof_vertical", "thesis_3dof", "ur5", "panda")
EXTRA_MODES = ("computed_torque", "berghuis", "whitcomb", "canudas_nonlinear")


def run(path: str) -> None:
    import thesis_ctl
    from thesis_ctl.controllers import REGISTRY, make
    from thesis_ctl.measurement import MeasurementModel
    from thesis_ctl.tuning.references import reference_for

    warnings.simplefilter("ignore")
    out: dict[str, np.ndarray] = {}
    loops: dict[str, str] = {}
    for arm in ARMS:
        plant = thesis_ctl.load_robot(arm)
        n = plant.n
        modes = {
            "cont": {},
            "samp": {"control_period": 1e-3},
            "noise": {"measurement": MeasurementModel(velocity_noise=0.02)},
            "euler": {"method": "euler"},
            "dist": {"disturbance": lambda t, n=n: np.full(n, 0.05)},
        }
        ref = reference_for(plant)  # thesis signals, or sines within the arm's limits
        for law in REGISTRY:
            for mode, kw in modes.items():
                if mode in ("euler", "dist") and law not in EXTRA_MODES:
                    continue
                adaptive = getattr(REGISTRY[law], "adaptive", False)
                for par in ("auto", "base") if adaptive else ("-",):
                    key = f"{arm}|{law}|{mode}|{par}"
                    try:
                        c = make(
                            law, plant.copy(), **({} if par == "-" else {"parameterization": par})
                        )
                        dur = 0.1 if (arm == "panda" and law == "canudas_adaptive") else 0.2
                        r = thesis_ctl.simulate(
                            plant,
                            c,
                            ref,
                            duration=dur,
                            theta0="half" if c.adaptive else "zero",
                            raise_on_divergence=False,
                            **kw,
                        )
                    except Exception as exc:
                        out[key + "|error"] = np.array(type(exc).__name__ + str(exc)[:200])
                        continue
                    for f in FIELDS:
                        a = getattr(r, f)
                        if a is not None:
                            out[f"{key}|{f}"] = a
                    d = r.divergence
                    out[key + "|div"] = np.array("" if d is None else f"{d.t!r} {d.cause}")
                    loops[key] = r.meta.get("loop", "-")
    np.savez(path, **out)
    print(f"{len(loops)} runs; loops: {dict(collections.Counter(loops.values()))}")


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    ka, kb = set(a.files), set(b.files)
    bad = [k for k in sorted(ka & kb) if a[k].shape != b[k].shape or not np.array_equal(a[k], b[k])]
    runs = {k.rsplit("|", 1)[0] for k in ka}
    print(
        f"{len(runs)} set-ups, {len(ka & kb)} arrays compared: {len(bad)} differ {bad[:10]}; "
        f"keys only in one file: {len(ka ^ kb)} {sorted(ka ^ kb)[:5]}"
    )
    return 1 if bad or ka ^ kb else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "run":
        run(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
