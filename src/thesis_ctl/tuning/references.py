"""The reference a run follows on an arm: the thesis's signals on a thesis arm, else a generic
reference kept inside the arm's position limits and within half of each joint's velocity limit
and effort-allowed acceleration (:func:`thesis_ctl.tuning.bounds.reference_caps`)."""

from __future__ import annotations

from thesis_ctl.trajectories import make_reference, thesis_default_letters
from thesis_ctl.tuning.bounds import reference_caps

__all__ = ["reference_for"]


def reference_for(robot, trajectory: str | None = None, seed: int = 0):
    """The reference of ``trajectory`` for ``robot``; by default the arm's thesis signals (a
    bundled thesis arm) or ``sines`` around its home posture (any other arm). Generic references
    keep within half of each joint's URDF velocity limit and effort-allowed acceleration
    (:func:`thesis_ctl.tuning.bounds.reference_caps`)."""
    if trajectory:
        spec = trajectory
    elif robot.thesis_arm is not None:
        spec = thesis_default_letters(robot.thesis_arm.removesuffix("_exact"))
    else:
        spec = "sines"
    v_cap, a_cap = reference_caps(robot)  # generic references within the arm's limits
    return make_reference(
        spec,
        robot.n,
        lower=robot.lower,
        upper=robot.upper,
        seed=seed,
        centre=robot.q_home,
        velocity_limit=v_cap,
        acceleration_limit=a_cap,
    )
