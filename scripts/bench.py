"""Benchmark the closed loop against its Pinocchio floor (and, optionally, MuJoCo).

For every case (arm × law) it measures, in one process and one run:

* framework: µs per closed-loop step of ``thesis_ctl.simulate`` (RK4, dt = 1 ms, the law
  evaluated at every RK4 stage, divergence checks on, every step recorded), the median over
  repeats of one whole ``simulate`` call divided by its number of steps;
* floor: the Pinocchio calls that step makes, and cannot avoid under this scheme, replayed alone
  with the same arguments (µs per step). They are found by counting every call into
  ``pinocchio`` during two short runs of different lengths (the difference per step excludes
  set-up): 4 × aba on the plant plus, at each of the 4 stages, what the law's mathematics needs
  (computed torque: 1 rnea; a Slotine–Li regressor law: 2 joint-torque regressor calls; ...);
* ratio framework ÷ floor, from the repeats taken back to back (median of per-repeat ratios).

It also prints a reference floor, 4 × aba + 1 × rnea on the Panda (a zero-order-hold
torque), the same computed-torque loop in thesis_ctl's sampled-data mode at 1 kHz
(``control_period = dt``: the law once per step, τ held over it) against that floor, and
with ``--mujoco`` (extra ``bench``: ``pip install -e .[bench]``) the same
computed-torque loop in MuJoCo on the same Panda: the example-robot-data URDF with visual,
collision and ``<dynamics>`` elements stripped and the fingers fixed, ``mj_forward`` +
``mj_mulM`` for τ = M(q) a_des + h once per step, then ``mj_step`` with MuJoCo's RK4.

Adaptive laws use the base (minimal) parameterization by default (Pinocchio's regressor), so the
floor is Pinocchio calls on every arm; ``--parameterization auto`` uses the thesis's hand
regressors on the thesis arms instead (their floor then counts only the ABA calls).

No timing is asserted anywhere: the machine is shared and noisy; read the ratios. The last lines
compare the issue's targets (sampled computed torque ≤ 1.0 × MuJoCo and ≤ 1.8 × its floor,
Berghuis on the 7-DOF Panda ≤ 2.5 × its floor) with what was measured.

The framework runs the compiled loop (``thesis_ctl._native``) when it is available;
``--python-loop`` times the Python loop instead (``THESIS_CTL_NATIVE=0``: the same numbers, bit
for bit).

Example::

    python scripts/bench.py --json bench.json            # full run, ~2 min on 2 cores
    python scripts/bench.py --quick --mujoco             # a fast look
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pinocchio as pin

import thesis_ctl
from thesis_ctl import _native
from thesis_ctl.controllers import REGISTRY, make
from thesis_ctl.controllers.adaptive import AdaptiveController
from thesis_ctl.trajectories import make_reference, thesis_default_letters

ARMS = ("thesis_2dof_vertical", "ur5", "panda")


# --------------------------------------------------------------------------- cases
def default_laws() -> list[str]:
    """Computed torque and every law with a continuous state (adaptive or observer)."""
    laws = ["computed_torque"]
    probe = thesis_ctl.load_robot("thesis_2dof_vertical")
    for law_id, cls in REGISTRY.items():
        if law_id in laws:
            continue
        try:
            if cls.adaptive or make(law_id, probe.copy()).nz > 0:
                laws.append(law_id)
        except Exception:  # a law that cannot be built on this arm is still benchmarked
            laws.append(law_id)
    return laws


def build_case(arm: str, law: str, parameterization: str):
    plant = thesis_ctl.load_robot(arm)
    if plant.name.startswith("thesis_"):
        spec = thesis_default_letters(plant.name.removesuffix("_exact"))
    else:
        spec = "sines"
    reference = make_reference(
        spec,
        plant.n,
        lower=plant.lower,
        upper=plant.upper,
        seed=0,
        centre=getattr(plant, "q_home", None),
    )
    kw = {}
    if issubclass(REGISTRY[law], AdaptiveController):
        kw["parameterization"] = parameterization
    controller = make(law, plant.copy(), **kw)
    return plant, controller, reference


def run(plant, controller, reference, duration, dt=1e-3, control_period=None, friction=True):
    return thesis_ctl.simulate(
        plant,
        controller,
        reference,
        duration=duration,
        dt=dt,
        theta0="half" if controller.adaptive else "zero",
        raise_on_divergence=False,
        control_period=control_period,
        friction=friction,
    )


def time_sampled_ct(plant, reference, duration, dt, repeats, friction=True):
    """µs per step of computed torque sampled at 1/dt (τ held over the step, the law evaluated
    once per step), the median over repeats, and each repeat's value. ``friction=False``: the
    ideal rigid-body plant (as the MuJoCo model, whose ``<dynamics>`` are stripped)."""
    law = make("computed_torque", plant.copy())
    run(plant, law, reference, 0.05, dt, control_period=dt, friction=friction)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = run(plant, law, reference, duration, dt, control_period=dt, friction=friction)
        times.append((time.perf_counter() - t0) / (len(res.t) - 1) * 1e6)
    return statistics.median(times), times


# --------------------------------------------------------------------------- the floor
class PinocchioTap:
    """Count (and keep the arguments of) every call into the ``pinocchio`` module."""

    def __init__(self):
        self.calls: list[tuple[str, object, tuple]] = []
        self._saved: dict[str, object] = {}

    def __enter__(self):
        for name in dir(pin):
            obj = getattr(pin, name)
            if type(obj).__name__ == "function" and type(obj).__module__ == "Boost.Python":
                self._saved[name] = obj
                setattr(pin, name, self._wrap(name, obj))
        return self

    def __exit__(self, *exc):
        for name, obj in self._saved.items():
            setattr(pin, name, obj)

    def _wrap(self, name, f):
        calls = self.calls

        def tapped(*args):
            calls.append(
                (name, f, tuple(np.array(a) if isinstance(a, np.ndarray) else a for a in args))
            )
            return f(*args)

        return tapped


def pinocchio_calls_per_step(plant, controller, reference, dt=1e-3):
    """{function: calls per step} and one step's worth of recorded calls (for the replay)."""
    counts = []
    kept = None
    for steps in (10, 30):
        with PinocchioTap() as tap:
            run(plant, controller, reference, steps * dt, dt)
        counts.append(Counter(name for name, _, _ in tap.calls))
        kept = tap.calls
    per_step = {}
    for name in set(counts[0]) | set(counts[1]):
        c = (counts[1][name] - counts[0][name]) / 20
        if c > 0:
            per_step[name] = c
    replay = []
    for name, c in per_step.items():
        mine = [(f, args) for nm, f, args in kept if nm == name]
        replay += mine[-round(c) :] if round(c) >= 1 else []
    return per_step, replay


def time_replay(replay, repeats: int = 2000) -> float:
    """µs to make the recorded calls once: the median of 5 batches of ``repeats``."""
    batches = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            for f, args in replay:
                f(*args)
        batches.append((time.perf_counter() - t0) / repeats)
    return statistics.median(batches) * 1e6


def describe_calls(per_step: dict[str, float]) -> str:
    short = {
        "aba": "aba",
        "rnea": "rnea",
        "computeJointTorqueRegressor": "regressor",
        "computeGeneralizedGravity": "gravity",
        "computeCoriolisMatrix": "coriolis",
        "computeRNEADerivatives": "rnea_deriv",
        "nonLinearEffects": "nle",
        "crba": "crba",
    }
    parts = sorted(per_step.items(), key=lambda kv: (-kv[1], kv[0]))
    return " + ".join(f"{c:g}×{short.get(k, k)}" for k, c in parts)


# --------------------------------------------------------------------------- MuJoCo
def mujoco_panda(plant, dt):
    """MuJoCo model of the same 7-joint Panda (None, reason) if MuJoCo is unavailable."""
    try:
        import mujoco
    except ImportError:
        return None, "mujoco not installed (pip install -e .[bench])"
    from lxml import etree

    from thesis_ctl.loading import resolve_source

    path = resolve_source("panda").path
    root = etree.fromstring(path.read_bytes())
    for tag in ("visual", "collision", "dynamics"):
        for el in root.iter(tag):
            el.getparent().remove(el)
    for j in root.iter("joint"):
        if j.get("name") in plant.locked_joints:
            j.set("type", "fixed")
            for child in list(j):
                if child.tag in ("limit", "axis"):
                    j.remove(child)
    xml = etree.tostring(root).decode()
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.timestep = dt
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # no joint-limit forces
    model.opt.gravity[:] = np.asarray(plant.model.gravity.linear)
    if model.nv != plant.n:
        return None, f"MuJoCo model has {model.nv} dofs, expected {plant.n}"
    return model, None


def mujoco_check(model, plant) -> float:
    """max |M_mujoco − M_pinocchio| / max |M| and the same for the bias at a random state."""
    import mujoco

    rng = np.random.default_rng(1)
    q, v, _ = plant.random_state(rng)
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.qvel[:] = v
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    err_m = np.abs(M - plant.M(q)).max() / np.abs(plant.M(q)).max()
    h = plant.nle(q, v)
    err_h = np.abs(data.qfrc_bias - h).max() / np.abs(h).max()
    return float(max(err_m, err_h))


def mujoco_ct_loop(model, plant, reference, duration, dt, kp=100.0, kd=20.0):
    """µs per step of computed torque in MuJoCo (τ held over the step) and max |e|."""
    import mujoco

    data = mujoco.MjData(model)
    r0, rd0, _ = reference(0.0)
    data.qpos[:] = r0
    data.qvel[:] = rd0
    n_steps = round(duration / dt)
    ma = np.zeros(model.nv)
    max_e = 0.0
    forward, mul_m, step = mujoco.mj_forward, mujoco.mj_mulM, mujoco.mj_step
    t0 = time.perf_counter()
    # the reference on the step grid in one vectorised call (as simulate evaluates it, in
    # chunks; a Reference's __call__ costs ~0.1 ms, more than the MuJoCo step itself)
    grid = np.arange(n_steps) * dt
    R, RD, RDD = reference.evaluate(grid) if hasattr(reference, "evaluate") else (None,) * 3
    for k in range(n_steps):
        r, rd, rdd = (R[k], RD[k], RDD[k]) if R is not None else reference(k * dt)
        q, v = data.qpos, data.qvel
        forward(model, data)
        a_des = rdd - kd * (v - rd) - kp * (q - r)
        mul_m(model, data, ma, a_des)
        data.qfrc_applied[:] = ma + data.qfrc_bias
        step(model, data)
    elapsed = time.perf_counter() - t0
    r, _, _ = reference(n_steps * dt)
    max_e = float(np.abs(data.qpos - r).max())
    return elapsed / n_steps * 1e6, max_e


# --------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", metavar="OUT", help="write the table (and settings) as JSON")
    parser.add_argument("--quick", action="store_true", help="short runs, fewer repeats")
    parser.add_argument("--arms", default=",".join(ARMS), help="comma list (default: %(default)s)")
    parser.add_argument(
        "--laws",
        help="comma list of law ids (default: computed torque and "
        "every adaptive/observer law in the registry)",
    )
    parser.add_argument(
        "--parameterization",
        default="base",
        help="of the adaptive laws (default base; auto = thesis regressors)",
    )
    parser.add_argument(
        "--duration", type=float, help="simulated s per repeat (default 2, quick 0.5)"
    )
    parser.add_argument("--repeats", type=int, help="repeats per case (default 5, quick 3)")
    parser.add_argument(
        "--mujoco", action="store_true", help="also time computed torque in MuJoCo on the Panda"
    )
    parser.add_argument(
        "--python-loop",
        action="store_true",
        help="time the Python loop (THESIS_CTL_NATIVE=0), not the compiled one",
    )
    args = parser.parse_args(argv)
    if args.python_loop:
        os.environ["THESIS_CTL_NATIVE"] = "0"

    duration = args.duration or (0.5 if args.quick else 2.0)
    repeats = args.repeats or (3 if args.quick else 5)
    dt = 1e-3
    arms = [a for a in args.arms.split(",") if a]
    laws = args.laws.split(",") if args.laws else default_laws()
    rows = []
    load_start = os.getloadavg()
    print(
        f"load average {load_start[0]:.2f} on {os.cpu_count()} CPUs (other processes distort "
        "µs; the ratios are taken back to back)"
    )
    print(f"closed loop: {_native.status()}")
    print(
        f"thesis_ctl closed-loop benchmark: RK4, dt = {dt * 1e3:g} ms, {duration:g} s simulated "
        f"per repeat, median of {repeats} repeats; adaptive laws: {args.parameterization} "
        "parameterization\nfloor = the Pinocchio calls one step makes under this scheme (law "
        "evaluated at each of the 4 RK4 stages), replayed alone in this process\n"
    )
    header = f"{'arm':22s} {'law':22s} {'framework':>10s} {'floor':>8s} {'ratio':>6s}  calls/step"
    print(header)
    print("-" * len(header) + "-" * 20)
    issue_floor = None
    for arm in arms:
        for law in laws:
            try:
                plant, controller, reference = build_case(arm, law, args.parameterization)
            except Exception as exc:
                print(f"{arm:22s} {law:22s} cannot build: {exc}")
                rows.append({"arm": arm, "law": law, "error": str(exc)})
                continue
            per_step, replay = pinocchio_calls_per_step(plant, controller, reference, dt)
            run(plant, controller, reference, 0.05, dt)  # warm-up
            fw, fl, ratios = [], [], []
            steps = 0
            diverged = None
            loop = None
            for _ in range(repeats):
                t0 = time.perf_counter()
                res = run(plant, controller, reference, duration, dt)
                elapsed = time.perf_counter() - t0
                steps = max(len(res.t) - 1, 1)
                if res.divergence is not None:
                    diverged = res.divergence.to_dict()
                loop = res.meta.get("loop")
                us = elapsed / steps * 1e6
                floor_us = time_replay(
                    replay, repeats=max(200, min(2000, 20000 // max(len(replay), 1)))
                )
                fw.append(us)
                fl.append(floor_us)
                ratios.append(us / floor_us)
            row = {
                "arm": arm,
                "n": plant.n,
                "law": law,
                "parameterization": getattr(getattr(controller, "param", None), "kind", None),
                "nz": controller.nz,
                "framework_us": statistics.median(fw),
                "floor_us": statistics.median(fl),
                "ratio": statistics.median(ratios),
                "framework_us_all": fw,
                "floor_us_all": fl,
                "pinocchio_calls_per_step": per_step,
                "steps": steps,
                "diverged": diverged,
                "loop": loop,
            }
            rows.append(row)
            flag = "  (diverged at t = {:.3g} s)".format(diverged["t"]) if diverged else ""
            if loop and loop != "compiled":
                flag += f"  [{loop.removeprefix('compiled, ')}]"
            print(
                f"{arm:22s} {law:22s} {row['framework_us']:10.1f} {row['floor_us']:8.1f} "
                f"{row['ratio']:6.2f}  {describe_calls(per_step)}{flag}"
            )
            sys.stdout.flush()
            if arm == "panda" and law == "computed_torque":
                abas = [c for c in replay if c[0] is _raw("aba")][:4]
                rneas = [c for c in replay if c[0] is _raw("rnea")][:1]
                if len(abas) == 4 and len(rneas) == 1:
                    issue_floor = time_replay(abas + rneas)
                ct_panda = (plant, reference, row)
    out = {
        "settings": {
            "dt": dt,
            "duration": duration,
            "repeats": repeats,
            "parameterization": args.parameterization,
            "method": "rk4",
        },
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "pinocchio": pin.__version__,
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
            "load_average_at_start": load_start,
            "load_average_at_end": os.getloadavg(),
        },
        "rows": rows,
    }
    if issue_floor is not None:
        print(f"\nreference floor, Panda, 4 × aba + 1 × rnea from Python: {issue_floor:.1f} µs")
        out["issue_floor_panda_4aba_1rnea_us"] = issue_floor
        plant, reference, _ = ct_panda
        out["sampled_ct_panda"] = {"control_period": dt}
        for fr, label in ((True, "plant friction"), (False, "ideal plant")):
            held, held_all = time_sampled_ct(plant, reference, duration, dt, repeats, fr)
            floor_now = time_replay(abas + rneas)
            print(
                f"computed torque sampled at {1 / dt:g} Hz on the Panda, {label} (τ held over "
                f"the step): {held:.1f} µs/step, {held / floor_now:.2f} × that floor (re-timed: "
                f"{floor_now:.1f} µs)"
            )
            out["sampled_ct_panda"]["friction" if fr else "ideal"] = {
                "us_per_step": held,
                "us_all": held_all,
                "floor_us": floor_now,
                "ratio_over_floor": held / floor_now,
            }
    if args.mujoco and "panda" in arms and "computed_torque" in laws:
        plant, reference, row = ct_panda
        model, why = mujoco_panda(plant, dt)
        if model is None:
            print(f"MuJoCo: skipped ({why})")
            out["mujoco"] = {"skipped": why}
        else:
            mismatch = mujoco_check(model, plant)
            mj_duration = max(duration, 1.0)
            mujoco_ct_loop(model, plant, reference, 0.1, dt)  # warm-up
            times = []
            fw = []
            held = []
            for _ in range(repeats):
                us, max_e = mujoco_ct_loop(model, plant, reference, mj_duration, dt)
                times.append(us)
                t0 = time.perf_counter()
                # the ideal plant, as the MuJoCo model (its <dynamics> are stripped)
                law = make("computed_torque", plant.copy())
                res = run(plant, law, reference, mj_duration, dt, friction=False)
                fw.append((time.perf_counter() - t0) / (len(res.t) - 1) * 1e6)
                held.append(time_sampled_ct(plant, reference, mj_duration, dt, 1, False)[0])
            mj = statistics.median(times)
            ours = statistics.median(fw)
            ours_held = statistics.median(held)
            print(
                f"MuJoCo {__import__('mujoco').__version__} computed torque on the same Panda "
                f"(τ held over the step, mj_step RK4): {mj:.1f} µs/step; thesis_ctl on the "
                f"ideal plant (τ re-evaluated at every stage) {ours:.1f} µs/step in the same run: "
                f"ratio {ours / mj:.2f}\n  (model check: max relative |M|, |h| mismatch vs "
                f"Pinocchio {mismatch:.1e}; final |e| in MuJoCo {max_e:.1e} rad)\n"
                f"thesis_ctl sampled at {1 / dt:g} Hz on the ideal plant (τ held over the step "
                f"and no <dynamics>, as the MuJoCo model): {ours_held:.1f} µs/step, ratio "
                f"{ours_held / mj:.2f} to MuJoCo"
            )
            out["mujoco"] = {
                "version": __import__("mujoco").__version__,
                "us_per_step": mj,
                "us_all": times,
                "thesis_ctl_ct_us_same_run": ours,
                "ratio_thesis_ctl_over_mujoco": ours / mj,
                "thesis_ctl_sampled_ct_us_same_run": ours_held,
                "ratio_sampled_over_mujoco": ours_held / mj,
                "model_mismatch": mismatch,
                "final_abs_error": max_e,
            }
    out["targets"] = targets(out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
        print(f"\nwrote {args.json}")
    return 0


def targets(out: dict) -> list[dict]:
    """Print and return the issue's targets against what this run measured."""
    rows = []
    mj = out.get("mujoco", {})
    sampled = out.get("sampled_ct_panda", {}).get("ideal")
    if mj.get("us_per_step") and "ratio_sampled_over_mujoco" in mj:
        rows.append(
            {
                "target": "computed torque sampled at 1 kHz (ideal Panda) ≤ 1.0 × MuJoCo",
                "measured": mj["ratio_sampled_over_mujoco"],
                "bound": 1.0,
            }
        )
    if sampled:
        rows.append(
            {
                "target": "computed torque sampled at 1 kHz (ideal Panda) ≤ 1.8 × 4 aba + 1 rnea",
                "measured": sampled["ratio_over_floor"],
                "bound": 1.8,
            }
        )
    for row in out["rows"]:
        if row.get("arm") == "panda" and row.get("law") == "berghuis" and "ratio" in row:
            rows.append(
                {
                    "target": "berghuis, continuous, Panda (7 DOF) ≤ 2.5 × its floor",
                    "measured": row["ratio"],
                    "bound": 2.5,
                }
            )
    if rows:
        print("\ntargets (issue 14):")
    for r in rows:
        r["met"] = r["measured"] <= r["bound"]
        print(f"  {r['target']}: {r['measured']:.2f} — {'met' if r['met'] else 'NOT met'}")
    return rows


def _raw(name):
    return getattr(pin, name)


if __name__ == "__main__":
    sys.exit(main())
