"""Studies the thesis motivates but never ran: velocity noise, encoder quantisation, payload steps.

* **Velocity noise.** Berghuis-type laws and the observers exist because measured velocity is
  noisy, yet chapter 5 simulates no noise. Every law runs on the vertical 2-DOF arm (signals
  I–J) with white velocity noise of standard deviation σ and with quantised encoders; laws that
  measure q only must be flat in σ.
* **Payload.** The plant's payload steps during the run; a law adapting only the payload mass
  (``parameterization="payload:FRAME"``) tracks the change — on the 2-DOF payload arm (the
  thesis's m_p, Figs. 5.62–5.65) and on ur5 (a mass at ``tool0``).

Both are run by ``thesis-ctl reproduce`` (unless ``--tables-only``) and written as sections of
the same report, each with the command that reproduces a single cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from thesis_ctl.experiments import RunOutcome, RunSpec, run_many

__all__ = ["NOISE_LEVELS", "QUANTISATION_BITS", "StudyResults", "run_studies"]

#: Velocity-noise standard deviations (rad/s), white, sampled every step.
NOISE_LEVELS = (0.0, 0.01, 0.05)
#: Encoder resolutions as counts per revolution (2^bits).
QUANTISATION_BITS = (16, 12)
#: The arm, signals, duration and steps of the noise study.
NOISE_ARM, NOISE_SIGNALS, NOISE_DURATION = "thesis_2dof_vertical", "IJ", 5.0
#: Laws whose printed settings need a small step (Tables V–VI, errata C14) run shorter, finer.
SMALL_STEP_LAWS = {
    "canudas_adaptive": 2.5e-4,
    "observer_uncertainty": 2.5e-4,
    "observer_tracking": 2.5e-4,
}
SMALL_STEP_DURATION = 3.0

PAYLOAD_CASES: tuple[tuple[str, str, str, str, dict[str, float], float, float], ...] = (
    # (key, robot, frame, law, gains, payload before → after at t_step)
    ("2dof", "thesis_2dof_payload", "payload", "berghuis", {}, 0.5, 2.0),
    ("ur5", "ur5", "tool0", "berghuis", {"kg": 1.0}, 0.0, 2.0),
)
PAYLOAD_DURATION, PAYLOAD_STEP_T = 10.0, 5.0


@dataclass
class StudyResults:
    noise: dict[tuple[str, str], RunOutcome]  # (law, condition) → outcome
    payload: dict[str, RunOutcome]
    laws: list[str]
    conditions: list[str]
    duration_scale: float = 1.0


def _condition_name(sigma: float | None = None, bits: int | None = None) -> str:
    if bits is not None:
        return f"encoder 2^{bits}"
    return f"σ = {sigma:g}"


def _noise_spec(key, law, duration, dt, save, **measurement) -> RunSpec:
    return RunSpec(
        key=key,
        robot=NOISE_ARM,
        law=law,
        trajectory=NOISE_SIGNALS,
        duration=duration,
        dt=dt,
        theta0="zero",
        seed=1,
        save=save,
        record_every=max(1, round(1e-3 / dt)),
        **measurement,
    )


def noise_specs(laws, *, duration_scale: float = 1.0, save: str | None = None):
    """(law, condition, RunSpec) of the noise study: every law at each σ, and with quantised
    encoders (the small-step q-only laws at the extreme σ only: they are costly and cannot
    see σ anyway)."""
    from thesis_ctl.controllers import get

    specs = []
    for law in laws:
        small = law in SMALL_STEP_LAWS
        dt = SMALL_STEP_LAWS.get(law, 1e-3)
        dur = (SMALL_STEP_DURATION if small else NOISE_DURATION) * duration_scale
        for sigma in (NOISE_LEVELS[0], NOISE_LEVELS[-1]) if small else NOISE_LEVELS:
            key = f"noise-{law}-sigma{sigma:g}"
            specs.append(
                (
                    law,
                    _condition_name(sigma=sigma),
                    _noise_spec(key, law, dur, dt, save, velocity_noise=sigma),
                )
            )
        if small and get(law).measures == ("q",):
            continue  # costly; their quantisation response is as the other q-only laws'
        for bits in QUANTISATION_BITS:
            key = f"quant-{law}-{bits}bit"
            res = 2 * math.pi / 2**bits
            specs.append(
                (
                    law,
                    _condition_name(bits=bits),
                    _noise_spec(key, law, dur, dt, save, encoder_resolution=res),
                )
            )
    return specs


def payload_specs(*, duration_scale: float = 1.0, save: str | None = None):
    specs = []
    for key, robot, frame, law, gains, before, after in PAYLOAD_CASES:
        specs.append(
            (
                key,
                RunSpec(
                    key=f"payload-{key}",
                    robot=robot,
                    law=law,
                    trajectory="sines",
                    duration=PAYLOAD_DURATION * duration_scale,
                    dt=1e-3,
                    theta0="true",
                    gains=gains,
                    parameterization=f"payload:{frame}",
                    payload=(before, frame),
                    payload_step=(PAYLOAD_STEP_T * duration_scale, after, frame),
                    save=save,
                    keep_result=True,  # the report's figure and table read θ̂(t)
                ),
            )
        )
    return specs


def run_studies(
    *,
    out: Path | None,
    workers: int | None = None,
    progress: bool = False,
    duration_scale: float = 1.0,
    laws: list[str] | None = None,
) -> StudyResults:
    """Run both studies (in parallel worker processes)."""
    from thesis_ctl.controllers import REGISTRY

    laws = laws or [k for k in REGISTRY if k != "accel_printed"]
    save = None if out is None else str(Path(out) / "runs")
    nspecs = noise_specs(laws, duration_scale=duration_scale, save=save)
    pspecs = payload_specs(duration_scale=duration_scale, save=save)
    outcomes = run_many(
        [s for *_, s in nspecs] + [s for _, s in pspecs],
        workers=workers,
        progress=progress,
        desc="studies",
    )
    return collect(laws, nspecs, pspecs, outcomes, duration_scale)


def collect(laws, nspecs, pspecs, outcomes, duration_scale: float = 1.0) -> StudyResults:
    """Sort the outcomes of ``noise_specs + payload_specs`` (in that order) into results."""
    k = len(nspecs)
    noise = {(law, cond): o for (law, cond, _), o in zip(nspecs, outcomes[:k], strict=True)}
    payload = {key: o for (key, _), o in zip(pspecs, outcomes[k:], strict=True)}
    conditions = [_condition_name(sigma=s) for s in NOISE_LEVELS] + [
        _condition_name(bits=b) for b in QUANTISATION_BITS
    ]
    return StudyResults(noise, payload, laws, conditions, duration_scale)


def report_sections(res: StudyResults, out: Path) -> list[str]:
    """Markdown sections (and figures in ``out/figures``) for the report."""
    from thesis_ctl.controllers import get

    k = res.duration_scale
    lines = [
        "## Study: velocity noise and encoder quantisation (not in the thesis)",
        "",
        f"Arm `{NOISE_ARM}`, signals {NOISE_SIGNALS}, θ̂(0) = 0, the law's defaults (the "
        f"printed settings), {NOISE_DURATION * k:g} s at dt = 1 ms "
        f"({SMALL_STEP_DURATION * k:g} s at dt = 0.25 ms for "
        f"{', '.join(f'`{k}`' for k in SMALL_STEP_LAWS)}, whose printed settings need a "
        "small step). White velocity noise of standard deviation σ (rad/s), sampled each "
        "step, seed 1; or encoders with 2^bits counts per revolution. Each cell is "
        "the largest joint's tracking error as percent of max. input. One cell, e.g.: "
        f"`thesis-ctl run --robot {NOISE_ARM} --controller berghuis --trajectory "
        f"{NOISE_SIGNALS} --duration {NOISE_DURATION * k:g} --velocity-noise 0.05 --seed 1`.",
        "",
        "| law | measures | " + " | ".join(res.conditions) + " | Δ from σ = 0 to "
        f"σ = {NOISE_LEVELS[-1]:g} |",
        "|---|---|" + "---|" * len(res.conditions) + "---|",
    ]
    flat_ok, flat_total = 0, 0
    for law in res.laws:
        cells = []
        vals = {}
        for cond in res.conditions:
            o = res.noise.get((law, cond))
            if o is None:
                cells.append("—")
                continue
            if o.status != "ok" or not o.metrics:
                cells.append(o.status)
                continue
            v = max(o.metrics["tracking_error_pct"])
            vals[cond] = v
            cells.append(f"{v:.4g}")
        a, b = vals.get(res.conditions[0]), vals.get(_condition_name(sigma=NOISE_LEVELS[-1]))
        delta = "—" if a is None or b is None else f"{b - a:+.3g}"
        measures = ",".join(get(law).measures)
        if measures == "q" and a is not None and b is not None:
            flat_total += 1
            flat_ok += abs(b - a) <= 1e-9 * max(1.0, abs(a))
        lines.append(f"| `{law}` | {measures} | " + " | ".join(cells) + f" | {delta} |")
    lines += [
        "",
        f"Laws that measure q only are unaffected by velocity noise: {flat_ok} of "
        f"{flat_total} give exactly the same numbers with and without it (they never see "
        "the velocity: the simulator hands them none). Laws that feed the measured "
        "velocity back degrade with σ; quantisation affects every law.",
        "",
    ]
    fig = _noise_figure(res, out / "figures" / "study-noise.png")
    if fig:
        lines += [f"![velocity noise study](figures/{fig.name})", ""]
    lines += [
        "## Study: payload step (not in the thesis)",
        "",
        f"The plant's payload steps at t = {PAYLOAD_STEP_T * k:g} s; the law (Berghuis [7]) "
        "adapts only the payload mass (`--parameterization payload:FRAME`: the rest of the "
        "model is known, the payload's own regressor column is adapted), starting from "
        f"the true initial mass, on a persistently exciting reference (`sines`), "
        f"{PAYLOAD_DURATION * k:g} s. (In the thesis's own parameterization m_p is not "
        "identifiable: its column is a combination of the others — `thesis-ctl "
        "crosscheck` reports rank 4 of 5 — so the Table III estimates need not approach "
        "m_p.)",
        "",
        "| arm | frame | payload before → after (kg) | estimate at the step | final estimate "
        "| final error (kg) |",
        "|---|---|---|---|---|---|",
    ]
    runs = {}
    for key, robot, frame, _law, _g, before, after in PAYLOAD_CASES:
        o = res.payload.get(key)
        r = None if o is None or o.status == "error" else o.load_result()
        if o is None or r is None:
            lines.append(
                f"| `{robot}` | `{frame}` | {before:g} → {after:g} | "
                f"{'—' if o is None else o.status} | | |"
            )
            continue
        runs[key] = (r, frame, before, after)
        th = r.state("theta_hat")[:, 0]
        k_step = max(0, int((r.t < r.meta["payload_change"]["t"]).sum()) - 1)
        lines.append(
            f"| `{robot}` | `{frame}` | {before:g} → {after:g} | {th[k_step]:.4g} | "
            f"{th[-1]:.4g} | {th[-1] - after:+.3g} |"
        )
    lines += [
        "",
        "One run: `thesis-ctl run --robot thesis_2dof_payload --controller berghuis "
        "--parameterization payload:payload --trajectory sines --theta0 true` (the CLI "
        "has no payload step; `thesis_ctl.simulate(..., payload_change=PayloadChange(t, "
        "mass, frame))` does).",
        "",
    ]
    fig = _payload_figure(runs, out / "figures" / "study-payload.png")
    if fig:
        lines += [f"![payload study](figures/{fig.name})", ""]
    return lines


def _noise_figure(res: StudyResults, path: Path):
    from thesis_ctl.controllers import get
    from thesis_ctl.plots import log_floor_figure

    series = {}
    for law in res.laws:
        xs, ys = [], []
        for s in NOISE_LEVELS:
            o = res.noise.get((law, _condition_name(sigma=s)))
            if o is not None and o.status == "ok" and o.metrics:
                xs.append(s)
                ys.append(max(o.metrics["tracking_error_pct"]))
        if xs:
            series[law + (" (q only)" if get(law).measures == ("q",) else "")] = (xs, ys)
    if not series:
        return None
    # exactly tracking laws (rounding-level errors, ~1e-9 %) sit below the floor: marked
    return log_floor_figure(
        series,
        path,
        floor=1e-2,
        xlabel="velocity noise σ (rad/s)",
        ylabel="max tracking error (% of max input)",
        title="Tracking error vs velocity noise",
    )


def _payload_figure(runs, path: Path):
    from thesis_ctl.plots import _plt, _save

    if not runs:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(runs), 1, figsize=(7.5, 2.4 * len(runs) + 0.4), squeeze=False)
    for ax, (key, (r, frame, before, after)) in zip(axes[:, 0], runs.items(), strict=True):
        ax.plot(r.t, r.state("theta_hat")[:, 0], lw=1.0, label="estimate m̂")
        tc = r.meta["payload_change"]["t"]
        ax.step(
            [r.t[0], tc, r.t[-1]],
            [before, after, after],
            where="post",
            color="k",
            ls="--",
            lw=0.8,
            label="true payload",
        )
        ax.set_ylabel(f"{key}: m (kg)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
        ax.set_title(f"{r.meta['robot']}, payload at {frame!r}", fontsize=9)
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    return _save(fig, path)
