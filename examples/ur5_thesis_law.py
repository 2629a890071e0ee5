"""A thesis law on a UR5: Whitcomb et al.'s adaptive law (thesis eqs. 3.1–3.2) tracking a
sum-of-sines reference on example-robot-data's UR5, from θ̂(0) = 0, with a plot of the tracking
error and of the parameter estimate.

    python examples/ur5_thesis_law.py                     # 5 s, writes ur5_whitcomb.png
    python examples/ur5_thesis_law.py --duration 1 --out /tmp/ur5.png --animate /tmp/ur5.html

``--animate`` also writes the HTML animation (needs ``pip install -e ".[viz]"``).
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # a file, no window
import matplotlib.pyplot as plt

import thesis_ctl
from thesis_ctl.controllers import make
from thesis_ctl.metrics import thesis_metrics
from thesis_ctl.trajectories import make_reference


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds (default 5)")
    p.add_argument("--out", default="ur5_whitcomb.png", help="the figure (PNG)")
    p.add_argument("--animate", metavar="OUT.html", help="also write an animation")
    args = p.parse_args(argv)

    plant = thesis_ctl.load_robot("ur5")  # the true arm (its URDF's parameters)
    law = make("whitcomb", plant.copy())  # the law's own model; generic gains for the UR5
    reference = make_reference(
        "sines", plant.n, lower=plant.lower, upper=plant.upper, centre=plant.q_home
    )
    result = thesis_ctl.simulate(plant, law, reference, duration=args.duration, dt=1e-3)
    if result.diverged:
        raise SystemExit(f"the run diverged: {result.meta['divergence']}")

    fig, (ax_e, ax_th) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax_e.plot(result.t, result.e)
    ax_e.set_ylabel("e = q − r (rad)")
    ax_e.legend([f"joint {i + 1}" for i in range(plant.n)], ncol=3, fontsize="small")
    ax_th.plot(result.t, result.state("theta_hat"), lw=0.8)
    ax_th.set_ylabel(r"$\hat\theta$")
    ax_th.set_xlabel("t (s)")
    fig.suptitle(f"whitcomb on ur5 ({reference.name}, θ̂(0) = 0)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    metrics = thesis_metrics(result)
    print(f"max tracking error per joint (%): {metrics['tracking_error_pct']}")
    print(f"wrote {args.out}")
    if args.animate:
        print(f"wrote {result.animate(args.animate, robot=plant)}")


if __name__ == "__main__":
    main()
