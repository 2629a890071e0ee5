"""Instructions per closed-loop step under callgrind: a load-independent before/after measure.

For each case it runs one 0.3 s ``simulate`` call on the Panda (300 steps, set-up included) under
``valgrind --tool=callgrind``, collecting only inside that call (a tiny C helper wraps it in
``CALLGRIND_TOGGLE_COLLECT``), and prints instructions ÷ 300; and the same for the floor, the
Pinocchio calls of one step replayed 300 times. Needs valgrind and its headers
(``apt-get install valgrind``) and a C compiler; each case takes about a minute.

    python scripts/count_instructions.py                  # the default cases
    python scripts/count_instructions.py --cases berghuis:cont,computed_torque:sampled
    PYTHONPATH=/path/to/other/src python scripts/count_instructions.py   # another tree
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

HELPER = r"""
#include <Python.h>
#include <valgrind/callgrind.h>
PyObject *cg_mark(PyObject *f) {
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
    PyObject *r = PyObject_CallNoArgs(f);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS_AT("marked");
    return r;
}
"""

FLOORS = {
    "4aba+1rnea": (("aba", 4), ("rnea", 1)),
    "4aba+4rnea": (("aba", 4), ("rnea", 4)),
    "4aba+8regressor": (("aba", 4), ("computeJointTorqueRegressor", 8)),
}
DEFAULT = (
    "computed_torque:sampled,computed_torque:cont,berghuis:cont,whitcomb:cont,"
    "floor:4aba+1rnea,floor:4aba+4rnea,floor:4aba+8regressor"
)
STEPS = 300


def child(case: str, helper: str) -> None:
    """Inside valgrind: set up, warm up, then the marked call."""
    import ctypes
    import warnings

    import numpy as np
    import pinocchio as pin

    import thesis_ctl
    from thesis_ctl.controllers import REGISTRY, make
    from thesis_ctl.controllers.adaptive import AdaptiveController
    from thesis_ctl.trajectories import make_reference

    warnings.simplefilter("ignore")
    plant = thesis_ctl.load_robot("panda")
    what, mode = case.split(":")
    if what == "floor":
        rng = np.random.default_rng(0)
        q, v, u = (rng.standard_normal(plant.n) for _ in range(3))
        law_model = plant.copy()
        calls = []
        for name, count in FLOORS[mode]:
            m, d = (plant.model, plant.data) if name == "aba" else (law_model.model, law_model.data)
            calls += [(getattr(pin, name), (m, d, q, v, u))] * count

        def go():
            for _ in range(STEPS):
                for f, args in calls:
                    f(*args)

    else:
        ref = make_reference(
            "sines", plant.n, lower=plant.lower, upper=plant.upper, seed=0, centre=plant.q_home
        )
        kw = {"control_period": 1e-3, "friction": False} if mode == "sampled" else {}
        extra = (
            {"parameterization": "base"} if issubclass(REGISTRY[what], AdaptiveController) else {}
        )
        law = make(what, plant.copy(), **extra)
        theta0 = "half" if law.adaptive else "zero"

        def go():
            thesis_ctl.simulate(plant, law, ref, duration=STEPS * 1e-3, theta0=theta0, **kw)

    go()  # warm-up (and the compiled loop's first-use build)
    lib = ctypes.PyDLL(helper)
    lib.cg_mark.restype = ctypes.py_object
    lib.cg_mark.argtypes = [ctypes.py_object]
    lib.cg_mark(go)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=DEFAULT, help="comma list of LAW:cont|sampled, floor:F")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(*args.child)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "mark.c"
        src.write_text(HELPER)
        helper = str(Path(tmp) / "libmark.so")
        include = sysconfig.get_paths()["include"]
        subprocess.run(
            ["cc", "-O0", "-shared", "-fPIC", f"-I{include}", str(src), "-o", helper], check=True
        )
        for case in args.cases.split(","):
            out = Path(tmp) / "cg.out"
            subprocess.run(
                [
                    "valgrind",
                    "--tool=callgrind",
                    "--collect-atstart=no",
                    f"--callgrind-out-file={out}",
                    sys.executable,
                    __file__,
                    "--child",
                    case,
                    helper,
                ],
                check=True,
                capture_output=True,
                env=os.environ.copy(),
            )
            total = 0
            for f in Path(tmp).glob("cg.out*"):
                for line in f.read_text().splitlines():
                    m = re.match(r"^(?:summary|totals):\s+(\d+)", line)
                    if m:
                        total = max(total, int(m.group(1)))
                f.unlink()
            print(f"panda {case:32s} {total / STEPS:12,.0f} instructions/step", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
