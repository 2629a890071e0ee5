"""``load_robot``: from a URDF path, a bundled thesis arm or an example-robot-data name to a Robot.

The pipeline never trusts the parsers (every rule, and the parser pitfall behind it:
``docs/validation.md``):

1. resolve the source to a file (``urdf/`` of this project, example-robot-data, or a path);
2. parse the XML strictly and validate the tree, numbers and inertias
   (:mod:`thesis_ctl.validate`), so nothing malformed reaches Pinocchio's parser;
3. reject floating/planar joints (fixed-base arms only) and unlocked mimic joints, turn URDF
   ``continuous`` joints into unbounded one-angle revolute joints (so q ∈ Rⁿ, nq = nv);
4. refuse a file with no movable joint (after the locks); build the model with Pinocchio from
   the checked XML (joints named like a link renamed in that copy, see :func:`load_robot`), lock
   the requested joints; ``effort``/``velocity`` 0 become ``inf`` (no limit given);
5. apply the armature convention (below), then check M(q) ≻ 0 and ABA finite.

Armature convention
-------------------
URDF has no rotor-inertia field. We read Drake's extension inside ``<transmission>``::

    <robot name="..." xmlns:drake="http://drake.mit.edu">
      <transmission name="joint2_transmission">
        <type>transmission_interface/SimpleTransmission</type>
        <joint name="joint2"/>
        <actuator name="joint2_motor">
          <drake:rotor_inertia value="0.5"/>
          <drake:gear_ratio value="1.0"/>
        </actuator>
      </transmission>

and set ``model.armature[joint] = rotor_inertia · gear_ratio²`` (the reflected rotor inertia,
as Drake's MultibodyPlant does). ``gear_ratio`` defaults to 1.

Locked joints and grippers
--------------------------
``load_robot(source, lock_joints=...)`` removes joints from the model, each held at a value:
a list of names (each held at 0, clipped into its limits) or a mapping name → value (``None``
for that default); :func:`parse_lock_joints` reads the CLI form ``NAME[=VALUE],...``.

One rule for grippers: an example-robot-data arm is the manipulator alone, so the joints that
open and close its gripper are locked by default (:data:`DEFAULT_LOCKS`: the Panda's two fingers,
z1's ``jointGripper``, so100/so101's ``gripper``, talos_arm's ``gripper_left_joint``, the
``*_GRIPPER_X*`` fingers of alex_sake_hands, and the fingers of baxter, bravo7_gripper and
tiago_pro, which only load with them locked: mimic or massless fingers). In example-robot-data
5.0.0 these are exactly the movable joints named ``*finger*`` or ``*gripper*``, except wrist
joints named after the gripper (``LeftGripperYaw``), which are not fingers, and finger_edu's,
which are the robot. The locked joints are listed by :meth:`Robot.describe` and in
``Robot.locked_joints``; an explicit ``lock_joints`` replaces the default (``lock_joints=()``
keeps the gripper as a joint). URDF files and the bundled arms lock nothing by default.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from lxml import etree

from thesis_ctl import validate
from thesis_ctl.errors import ConfigError, ModelError, UnknownNameError
from thesis_ctl.robot import Robot

__all__ = [
    "BUNDLED_DIR",
    "DRAKE_NS",
    "bundled_robots",
    "example_robot_data_names",
    "kinematic_tree",
    "load_robot",
    "parse_lock_joints",
    "resolve_source",
]

DRAKE_NS = "http://drake.mit.edu"
BUNDLED_DIR = Path(__file__).resolve().parent / "urdf"

#: Gripper joints locked by default for example-robot-data names (an explicit ``lock_joints``
#: replaces them): the joints that open and close the end effector (module docstring).
DEFAULT_LOCKS: dict[str, tuple[str, ...]] = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "panda_collision": ("panda_finger_joint1", "panda_finger_joint2"),
    "z1": ("jointGripper",),
    "so100": ("gripper",),
    "so101": ("gripper",),
    "talos_arm": ("gripper_left_joint",),
    "alex_sake_hands": (
        "Left_GRIPPER_X1",
        "Left_GRIPPER_X2",
        "Right_GRIPPER_X1",
        "Right_GRIPPER_X2",
    ),
    # mimic fingers: refused unless locked
    "baxter": (
        "l_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
        "r_gripper_l_finger_joint",
        "r_gripper_r_finger_joint",
    ),
    # massless fingers: refused unless locked
    "bravo7_gripper": ("bravo_finger1_joint", "bravo_finger2_joint"),
    # mimic fingers: refused unless locked
    "tiago_pro": tuple(
        f"gripper_{side}_{j}"
        for side in ("left", "right")
        for j in (
            "finger_joint",
            "inner_finger_left_joint",
            "inner_finger_right_joint",
            "outer_finger_right_joint",
            "fingertip_left_joint",
            "fingertip_right_joint",
        )
    ),
}

#: example-robot-data-loaders 5.0.0 maps "ur3" to UR5Loader (it loads the 21 kg UR5); we take the
#: UR3 file its own UR3Loader names.
_ERD_LOADER_FIXES: dict[str, object] = {"ur3": "UR3Loader"}

#: Flagged free_flyer by example-robot-data, but their URDFs are fixed-base arms.
_ERD_FIXED_BASE_ARMS = frozenset({"so100", "so101"})

#: Bundled URDFs that deliberately carry a negative reflected rotor inertia to reproduce a printed
#: model exactly (see urdf/README.md); loading them admits negative armature.
_NONPHYSICAL_OK_SUFFIX = "_exact"

_BIG_LIMIT = 1.0e6  # finite stand-in for an unbounded revolute joint during parsing


def bundled_robots() -> dict[str, Path]:
    """The arms shipped in ``urdf/`` (name → path)."""
    if not BUNDLED_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(BUNDLED_DIR.glob("*.urdf"))}


def example_robot_data_names() -> list[str]:
    """Names known to example-robot-data's loader (fixed- and floating-base)."""
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:  # pragma: no cover - dependency declared in pyproject
        return []
    return sorted(ROBOTS)


class Source(NamedTuple):
    """Where a robot comes from: its URDF, a short name, default locks, and (example-robot-data)
    the SRDF and reference posture that give its home configuration."""

    path: Path
    name: str
    default_locks: tuple[str, ...]
    srdf: Path | None = None
    posture: str | None = None


def resolve_source(source: str | os.PathLike) -> Source:
    """Map ``source`` to a :class:`Source` (URDF path, short name, default locked joints, ...).

    Raises
    ------
    ModelError
        A path that does not exist, or an example-robot-data robot with a floating base or
        no URDF.
    UnknownNameError
        A bare name that is neither bundled nor in example-robot-data.
    """
    if isinstance(source, os.PathLike) or (
        isinstance(source, str) and (os.sep in source or source.endswith(".urdf"))
    ):
        path = Path(source)
        if not path.is_file():
            raise ModelError("no such URDF file", source=str(source))
        return Source(path, path.stem, ())
    if not isinstance(source, str) or not source:
        raise ModelError(f"robot source must be a path or a name, got {source!r}")
    bundled = bundled_robots()
    if source in bundled:
        return Source(bundled[source], source, ())
    from example_robot_data.robots_loader import ROBOTS, getModelPath

    if source in ROBOTS:
        loader: Any = _ERD_LOADER_FIXES.get(source, ROBOTS[source])
        if isinstance(loader, str):
            from example_robot_data import robots_loader

            loader = getattr(robots_loader, loader)
        if getattr(loader, "free_flyer", False) and source not in _ERD_FIXED_BASE_ARMS:
            raise ModelError(
                "floating-base robot: thesis_ctl supports fixed-base arms only",
                source=source,
            )
        if not loader.urdf_filename:
            raise ModelError("example-robot-data ships no URDF for it", source=source)
        sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
        root = Path(getModelPath(sub))
        path = (root / sub).resolve()
        srdf = None
        if loader.srdf_filename:
            srdf = (root / loader.path / loader.srdf_subpath / loader.srdf_filename).resolve()
        posture = getattr(loader, "ref_posture", None)
        return Source(path, source, DEFAULT_LOCKS.get(source, ()), srdf, posture)
    raise UnknownNameError("robot", source, list(bundled) + sorted(ROBOTS))


def parse_lock_joints(text: str) -> dict[str, float | None]:
    """Parse the CLI form of ``lock_joints``: ``NAME[=VALUE],...`` → {name: value or None}.

    ``"jointGripper"`` → ``{"jointGripper": None}`` (held at the default, 0 clipped into its
    limits); ``"j1=0.5,j2"`` → ``{"j1": 0.5, "j2": None}``. Blanks around items are ignored; an
    empty text gives ``{}`` (lock nothing, i.e. no default locks either).

    Raises
    ------
    ConfigError
        An empty name, a value that is not a finite number, or a joint named twice.
    """
    out: dict[str, float | None] = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not name:
            raise ConfigError(f"--lock-joints: item {item!r} has no joint name (NAME[=VALUE])")
        if name in out:
            raise ConfigError(f"--lock-joints: joint {name!r} named twice")
        value: float | None = None
        if sep:
            try:
                value = float(raw)
            except ValueError:
                raise ConfigError(
                    f"--lock-joints: {name}={raw.strip()!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise ConfigError(f"--lock-joints: {name}={raw.strip()!r} is not finite")
        out[name] = value
    return out


def _lock_map(
    lock_joints: Mapping[str, float | None] | Sequence[str] | None, default: tuple[str, ...]
) -> dict[str, float | None]:
    if lock_joints is None:
        return dict.fromkeys(default)
    if isinstance(lock_joints, str):
        raise ModelError(
            f"lock_joints must be a list of names or a mapping name -> value, not the string "
            f"{lock_joints!r} (parse_lock_joints reads 'NAME[=VALUE],...')"
        )
    if isinstance(lock_joints, Mapping):
        return {str(k): (None if v is None else float(v)) for k, v in lock_joints.items()}
    return dict.fromkeys(str(k) for k in lock_joints)


def load_robot(
    source: str | os.PathLike,
    *,
    lock_joints: Mapping[str, float | None] | Sequence[str] | None = None,
    allow_negative_armature: bool | None = None,
) -> Robot:
    """Load a fixed-base arm.

    Parameters
    ----------
    source
        A URDF file path; the name of a file in the project's ``urdf/`` folder
        (``"thesis_3dof"``, ``"thesis_2dof_payload"``, ``"thesis_2dof_vertical"``, ...); or an
        example-robot-data name (``"ur5"``, ``"panda"``, ``"kinova"``, ...).
    lock_joints
        Joints to lock (remove from the model): a sequence of names, each held at 0 clipped
        into the joint's limits, or a mapping name → value (``None``: that default; a value
        outside the limits is refused). ``None`` means the default: the gripper joints of an
        example-robot-data arm (:data:`DEFAULT_LOCKS`), nothing for other sources.
        Mimic joints are not supported by Pinocchio's ABA, so they must be locked. A massless
        moving body is refused with the joints whose locking would fix it.
    allow_negative_armature
        Admit a negative ``drake:rotor_inertia`` (non-physical). Default: only for bundled
        ``*_exact`` arms, which use it to reproduce a printed model exactly.

    Returns
    -------
    Robot

    Raises
    ------
    ModelError
        Anything wrong with the file or the model, naming the file and the element; also a
        file with no movable joint once ``lock_joints`` are locked.
    UnknownNameError
        An unknown robot name (the message lists the closest ones).
    """
    path, name, default_locks, srdf, posture = resolve_source(source)
    src = str(path) if not isinstance(source, str) or os.sep in str(source) else f"{name} ({path})"
    bundled = path.resolve().parent == BUNDLED_DIR.resolve()
    if allow_negative_armature is None:
        allow_negative_armature = bundled and name.endswith(_NONPHYSICAL_OK_SUFFIX)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise ModelError(f"cannot read: {exc}", source=src) from None
    if size > validate.MAX_URDF_BYTES:
        raise ModelError(
            f"file is {size} bytes, more than the limit of {validate.MAX_URDF_BYTES}", source=src
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ModelError(f"cannot read: {exc}", source=src) from None
    root = validate.parse_urdf(data, src)
    lock_values = _lock_map(lock_joints, default_locks)
    locks = tuple(lock_values)
    summary = validate.validate_urdf(root, src, lock_joints=locks)
    joints = {j.name: j for j in summary.joints}
    for jn in locks:
        if jn not in joints:
            raise ModelError(f"lock_joints names unknown joint {jn!r}", source=src)
        if joints[jn].type == "fixed":
            raise ModelError(f"lock_joints: joint {jn!r} is fixed already", source=src)
    for j in summary.joints:
        if j.type in ("floating", "planar"):
            raise ModelError(
                f"{j.type} joint: thesis_ctl supports fixed-base arms with one-dof joints only",
                source=src,
                element=f"joint {j.name!r}",
            )
        if j.mimic is not None and j.name not in locks:
            mimics = sorted(k.name for k in summary.joints if k.mimic is not None)
            raise ModelError(
                f"mimic joint (of {j.mimic!r}) is not supported (Pinocchio's ABA and regressor "
                f"reject mimic joints); lock it, e.g. lock_joints={[*mimics, j.mimic]!r}",
                source=src,
                element=f"joint {j.name!r}",
            )

    moving = [j.name for j in summary.joints if j.type != "fixed" and j.name not in locks]
    if not moving:
        raise ModelError(_no_movable_joint(summary.joints, locks), source=src)

    # URDF lets a joint share a link's name (Gen3 lite's fixed joint "END_EFFECTOR", so100's
    # "gripper"). Pinocchio then has two frames of that name, and buildReducedModel (and any
    # untyped getFrameId) refuses them ("Several frames match the filter"). So in the copy given
    # to Pinocchio every such joint is renamed: a locked one to NAME__locked and a fixed one to
    # NAME__fixed (frames only, they stay so); a movable one to NAME__joint, given its own name
    # back once the model is reduced (Robot.joint_names are the URDF's; Robot.frame_id resolves
    # the shared name to the link).
    renamed = _clash_renames(root, summary.joints, locks)
    xml, unbounded = _prepare_xml(root, renamed)
    try:
        model = pin.buildModelFromXML(xml)
    except Exception as exc:  # Pinocchio raises RuntimeError/ValueError with its own text
        raise ModelError(f"Pinocchio could not build the model: {exc}", source=src) from None

    q_locked: dict[str, float] = {}
    if locks:
        ids = [model.getJointId(renamed.get(jn, jn)) for jn in locks]
        q_ref = pin.neutral(model)
        for jn, jid in zip(locks, ids, strict=True):
            iq = model.joints[jid].idx_q
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            wanted = lock_values[jn]
            if wanted is not None and not lo <= wanted <= hi:
                raise ModelError(
                    f"lock_joints: {jn}={wanted:g} is outside the joint's limits [{lo:g}, {hi:g}]",
                    source=src,
                    element=f"joint {jn!r}",
                )
            q_ref[iq] = q_locked[jn] = min(max(0.0, lo), hi) if wanted is None else wanted
        model = pin.buildReducedModel(model, ids, q_ref)

    original = {new: old for old, new in renamed.items()}
    for jid in range(1, model.njoints):
        if model.names[jid] in original:  # a movable joint named like a link: its own name back
            fid = model.getFrameId(model.names[jid], pin.FrameType.JOINT)
            model.names[jid] = model.frames[fid].name = original[model.names[jid]]
    unbounded = [original.get(jn, jn) for jn in unbounded]
    # URDF effort="0" / velocity="0" mean "not given" (the KUKA files write effort="0"): no
    # limit, in the model too, so nothing reading model.effortLimit saturates at 0.
    model.effortLimit = np.where(np.asarray(model.effortLimit) > 0, model.effortLimit, np.inf)
    model.velocityLimit = np.where(np.asarray(model.velocityLimit) > 0, model.velocityLimit, np.inf)

    for jn in unbounded:
        if model.existJointName(jn):
            iq = model.joints[model.getJointId(jn)].idx_q
            model.lowerPositionLimit[iq] = -math.inf
            model.upperPositionLimit[iq] = math.inf

    armature = _armature(root, model, src, allow_negative_armature, locks)
    model.armature = armature

    validate.validate_model(model, src)
    link_pm = _link_point_masses(root, model)
    robot = Robot(model, name=name, source=src, link_point_masses=link_pm)
    robot.physical = bool(np.all(armature >= 0))
    robot.urdf_xml = etree.tostring(root)
    robot.locked_joints = {jn: float(q_locked[jn]) for jn in locks}
    robot.q_home = _home(robot, srdf, posture)
    if bundled and name.startswith("thesis_"):
        robot.thesis_arm = name  # the *_exact variants keep their own id
    return robot


def _clash_renames(
    root: etree._Element, joints: Sequence[validate.JointSummary], locks: tuple[str, ...]
) -> dict[str, str]:
    """Joint name → the name it gets in Pinocchio's copy, for every joint named like a link
    (see :func:`load_robot`); a new name that is taken already gets more underscores."""
    link_names = {link.get("name") for link in root.findall("link")}
    taken = link_names | {j.name for j in joints}
    out: dict[str, str] = {}
    for j in joints:
        if j.name not in link_names:
            continue
        suffix = "__locked" if j.name in locks else "__fixed" if j.type == "fixed" else "__joint"
        new = j.name + suffix
        while new in taken:
            new += "_"
        taken.add(new)
        out[j.name] = new
    return out


def _no_movable_joint(joints: Sequence[validate.JointSummary], locks: tuple[str, ...]) -> str:
    """The message for a file without a movable joint (after locks), with what would help."""
    movable = [j.name for j in joints if j.type != "fixed"]
    if movable:
        msg = (
            f"no movable joint after locking {sorted(locks)!r}: a robot needs at least one "
            f"(the file's movable joints are {movable!r}; lock fewer)"
        )
    else:
        what = f"its {len(joints)} joint(s) are all fixed" if joints else "it has no <joint>"
        msg = f"no movable joint: {what}, so there is nothing to control"
    return msg


def _home(robot: Robot, srdf: Path | None, posture: str | None) -> np.ndarray:
    """The home posture: the SRDF reference posture where example-robot-data has one (Panda's
    "default" keeps joints 1 and 3 from aligning, as they do at mid-range), else mid-range (0 for
    unbounded joints); always pushed 1 % of the range inside the limits."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = np.where(np.isfinite(robot.lower) & np.isfinite(robot.upper), 0.5 * (lo + hi), 0.0)
    values = _srdf_posture(srdf, posture) if srdf is not None else {}
    for i, jn in enumerate(robot.joint_names):
        if jn in values:
            x = values[jn]
            if not lo[i] <= x <= hi[i]:  # a revolute value may sit outside by whole turns
                x += 2 * np.pi * np.ceil((lo[i] - x) / (2 * np.pi)) if x < lo[i] else 0.0
                x -= 2 * np.pi * np.ceil((x - hi[i]) / (2 * np.pi)) if x > hi[i] else 0.0
            q[i] = x
    margin = 0.01 * (hi - lo)
    return np.clip(q, lo + margin, hi - margin)


def _srdf_posture(srdf: Path, posture: str | None) -> dict[str, float]:
    """{joint: value} of an SRDF ``<group_state>`` (the named posture, else the first)."""
    try:
        root = validate.parse_urdf(srdf.read_bytes(), str(srdf))  # an SRDF root is <robot> too
    except (OSError, ModelError):
        return {}
    states = root.findall("group_state")
    chosen = [g for g in states if g.get("name") == posture] or states[:1]
    out: dict[str, float] = {}
    for g in chosen:
        for j in g.findall("joint"):
            try:
                out[j.get("name")] = float(j.get("value"))
            except (TypeError, ValueError):
                continue
    return out


def kinematic_tree(robot: Robot):
    """The robot's URDF as a ``yourdfpy.URDF`` (kinematics only: meshes are never loaded),
    parsed from the XML that passed validation — an independent view of the kinematic tree,
    e.g. to cross-check Pinocchio's frames or to draw the arm.

    Raises
    ------
    ModelError
        The robot was not loaded from a URDF (``Robot.from_model``).
    """
    import io

    import yourdfpy

    xml = getattr(robot, "urdf_xml", None)
    if xml is None:
        raise ModelError("no URDF behind this robot (built from a pin.Model)", source=robot.source)
    return yourdfpy.URDF.load(
        io.BytesIO(xml),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )


def _prepare_xml(
    root: etree._Element, renamed: dict[str, str] | None = None
) -> tuple[str, list[str]]:
    """A copy of the (validated) tree with continuous joints as revolute and the joints of
    ``renamed`` (old → new name) renamed; the names of the continuous joints."""
    root = copy.deepcopy(root)
    unbounded = []
    for joint in root.iter("joint"):
        if joint.getparent() is not root:  # <joint> inside <transmission> etc.
            continue
        if renamed and joint.get("name") in renamed:
            joint.set("name", renamed[joint.get("name")])
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = etree.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", repr(-_BIG_LIMIT))
            limit.set("upper", repr(_BIG_LIMIT))
            unbounded.append(joint.get("name"))
    return etree.tostring(root, encoding="unicode"), unbounded


def _float_attr(el: etree._Element, attr: str, src: str, where: str) -> float:
    raw = el.get(attr)
    if raw is None:
        raise ModelError(f"attribute {attr!r} missing", source=src, element=where)
    try:
        x = float(raw)
    except ValueError:
        raise ModelError(f"{attr}={raw!r} is not a number", source=src, element=where) from None
    if not math.isfinite(x):
        raise ModelError(f"{attr}={raw!r} is not finite", source=src, element=where)
    return x


def _armature(
    root: etree._Element, model: pin.Model, src: str, allow_negative: bool, locks: tuple
) -> np.ndarray:
    """model.armature from the Drake transmission convention (see module docstring)."""
    arm = np.zeros(model.nv)
    seen: dict[str, str] = {}
    for k, tr in enumerate(root.findall("transmission")):
        tname = tr.get("name") or f"#{k + 1}"
        where = f"transmission {tname!r}"
        rotor_inertias = tr.findall(f"actuator/{{{DRAKE_NS}}}rotor_inertia")
        if not rotor_inertias:
            continue
        joint_names = [j.get("name") for j in tr.findall("joint")]
        if len(joint_names) != 1 or len(tr.findall("actuator")) != 1 or len(rotor_inertias) != 1:
            raise ModelError(
                "drake:rotor_inertia needs a simple transmission: one <joint>, one <actuator>",
                source=src,
                element=where,
            )
        jn = joint_names[0]
        if jn is None or not model.existJointName(jn):
            if jn in locks:
                continue
            raise ModelError(
                f"names joint {jn!r}, which is not a moving joint", source=src, element=where
            )
        actuator = tr.find("actuator")
        rotor = _float_attr(rotor_inertias[0], "value", src, where + " drake:rotor_inertia")
        gear_el = actuator.find(f"{{{DRAKE_NS}}}gear_ratio")
        gear = 1.0 if gear_el is None else _float_attr(gear_el, "value", src, where)
        if rotor < 0 and not allow_negative:
            raise ModelError(
                f"negative drake:rotor_inertia {rotor!r} is not physical "
                "(load_robot(..., allow_negative_armature=True) admits it)",
                source=src,
                element=where,
            )
        if jn in seen:
            raise ModelError(
                f"joint {jn!r} already has a rotor inertia from {seen[jn]}",
                source=src,
                element=where,
            )
        seen[jn] = where
        arm[model.joints[model.getJointId(jn)].idx_v] = rotor * gear * gear
    return arm


def _link_point_masses(
    root: etree._Element, model: pin.Model
) -> dict[tuple[str, tuple[float, float, float]], float]:
    """URDF links whose own inertial is a point mass (zero inertia about the com), on a moving
    body: (link, com offset in the link frame) → mass. ``Robot.with_payload`` replaces these."""
    out: dict[tuple[str, tuple[float, float, float]], float] = {}
    for link in root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        if inertial is None or not model.existFrame(name, pin.FrameType.BODY):
            continue
        mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
        if mass_el is None or inertia_el is None:
            continue
        mass = float(mass_el.get("value", "0"))
        moments = [
            float(inertia_el.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ]
        if mass <= 0 or any(abs(x) > 1e-12 * max(1.0, mass) for x in moments):
            continue
        if model.frames[model.getFrameId(name, pin.FrameType.BODY)].parentJoint == 0:
            continue
        origin = inertial.find("origin")
        xyz = (0.0, 0.0, 0.0)
        text = origin.get("xyz") if origin is not None else None
        if text:
            x, y, z = (float(c) for c in text.split())
            xyz = (x, y, z)
        out[(name, xyz)] = mass
    return out
