"""Strict checks on robot descriptions, before anything reaches Pinocchio and after.

Pinocchio's URDF parser (urdfdom) accepts negative masses, non-physical inertias,
``lower > upper``, zero axes and links with two parents; it only prints to stderr when a mass is
NaN, and it crashes the process on a 10,000-link chain. yourdfpy silently recovers broken XML and
fills missing inertia entries with 1.0. This module refuses all of that with a
:class:`~thesis_ctl.errors.ModelError` that names the file, the element and what is wrong, so the
loader can trust what it hands to Pinocchio:

1. :func:`parse_urdf`: bytes to an XML tree, strictly (no DTD, no entities, no network, no
   recovery, bounded size);
2. :func:`validate_urdf`: elements (misspellings refused), structure (names, one tree), numbers
   (finite, right arity, limits, axes) and physics (inertia consistency, no massless moving
   body); returns a :class:`UrdfSummary`;
3. :func:`check_mesh_path`: refuses mesh paths that escape the URDF's folder or a package root;
4. :func:`validate_model`: after the model is built, ``M(q)`` positive definite and ``aba``
   finite at a few configurations within the joint limits.

References
----------
.. [1] URDF XML specification, https://wiki.ros.org/urdf/XML
.. [2] P. M. Wensing, S. Kim, J.-J. E. Slotine, "Linear matrix inequalities for physically
   consistent inertial parameter identification", IEEE RA-L 3(1), 2018 (pseudo-inertia,
   triangle inequalities).
"""

from __future__ import annotations

import difflib
import math
import re
import warnings
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import unquote

import numpy as np
from lxml import etree

from thesis_ctl.errors import ModelError

if TYPE_CHECKING:
    import pinocchio

__all__ = [
    "INERTIA_ATOL",
    "INERTIA_RTOL",
    "JOINT_TYPES",
    "KNOWN_ELEMENTS",
    "MAX_DEPTH",
    "MAX_LINKS",
    "MAX_URDF_BYTES",
    "NEAR_MISS_CUTOFF",
    "JointSummary",
    "ModelWarning",
    "UrdfSummary",
    "check_mesh_path",
    "parse_urdf",
    "validate_model",
    "validate_urdf",
]

MAX_URDF_BYTES: int = 10 * 1024 * 1024
"""Largest URDF accepted (bytes); the biggest example-robot-data file (tiago_dual) is 205 KiB."""

MAX_LINKS: int = 512
"""Most links (and joints) accepted; the biggest example-robot-data robot has 130 links, and
Pinocchio's parser segfaults on a 10,000-link chain."""

MAX_DEPTH: int = 64
"""Most joints between the root and any link. Pinocchio's parser recurses once per level of the
tree (about 2.5 KiB of C stack each): measured crashes at 128 levels in a thread with a 256 KiB
stack, 512 with 1 MiB (Windows' default thread stack), ~3,500 on an 8 MiB main thread. The
deepest example-robot-data robot (tiago) is 21 levels deep."""

JOINT_TYPES: frozenset[str] = frozenset(
    {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}
)
"""The joint types of the URDF specification."""

INERTIA_RTOL: float = 1e-3
"""Relative tolerance of the inertia consistency check: the eigenvalues of ``Σ = ½ tr(I) 1 − I``,
i.e. ``½(λ_i + λ_j − λ_k)``, must be ``≥ −(INERTIA_RTOL · tr(I) + INERTIA_ATOL)``. It absorbs the
rounding of inertias printed with 4 significant digits (a flat plate sits on the boundary);
the published defects measured in example-robot-data are 2 % of the trace and more."""

INERTIA_ATOL: float = 1e-12
"""Absolute tolerance (kg m²) of the inertia consistency check: CAD round-off noise (icub has
entries of 1e-18 on bodies that are point masses); any real part is far above it."""

KNOWN_ELEMENTS: dict[str, frozenset[str]] = {
    "robot": frozenset({"link", "joint", "material", "transmission", "gazebo"}),
    "link": frozenset({"inertial", "visual", "collision"}),
    "joint": frozenset(
        {
            "origin",
            "parent",
            "child",
            "axis",
            "calibration",
            "dynamics",
            "limit",
            "mimic",
            "safety_controller",
        }
    ),
    "inertial": frozenset({"origin", "mass", "inertia"}),
    "visual": frozenset({"origin", "geometry", "material"}),
    "collision": frozenset({"origin", "geometry"}),
}
"""The child elements of the URDF specification [1]_ for each element whose children are checked.
An unknown child that is a near-miss of one of these (:data:`NEAR_MISS_CUTOFF`) is an error."""

_TOLERATED_ELEMENTS: dict[str, frozenset[str]] = {
    # extension blocks and elements that urdfdom skips and published files use; they pass silently
    "robot": frozenset({"ros2_control", "sensor"}),
    # a <material> or <verbose> inside <collision> (anymal, tiago, pr2, ...) is ignored by urdfdom
    "collision": frozenset({"material", "verbose"}),
}

NEAR_MISS_CUTOFF: float = 0.75
"""``difflib`` similarity ratio from which an unknown element is taken for a misspelling of a
known one (``inertail`` ~ ``inertial`` 0.88, ``orgin`` ~ ``origin`` 0.91, ``axes`` ~ ``axis``
0.75). The closest legitimate extension element in example-robot-data, ``collision_checking`` of
simple_humanoid, scores 0.67 against ``collision``."""


class ModelWarning(UserWarning):
    """A robot description loads, but something in it is ignored (an unknown element, a massless
    body with inertia welded to the world)."""


_AXIS_MIN_NORM = 1e-12
_LIMITED_TYPES = frozenset({"revolute", "prismatic"})
_AXIS_TYPES = frozenset({"revolute", "continuous", "prismatic", "planar"})
_INERTIA_ATTRIBUTES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_DOCTYPE = tuple("<!DOCTYPE".encode(codec) for codec in ("ascii", "utf-16-le", "utf-16-be"))
_URDF_VERSION = re.compile(r"1\.\d+")
_UNDECLARED_PREFIX = re.compile(r"Namespace prefix (\S+)")
_KNOWN_NAMESPACES = {
    "drake": "http://drake.mit.edu",
    "xacro": "http://www.ros.org/wiki/xacro",
}


# --------------------------------------------------------------------------------------------------
# Summary types


@dataclass(frozen=True)
class JointSummary:
    """One URDF joint, as validated.

    Attributes
    ----------
    name, type
        Joint name and URDF type (one of :data:`JOINT_TYPES`).
    parent, child
        Names of the parent and child links.
    axis
        The ``<axis xyz>`` as given (default ``(1, 0, 0)``) for revolute, continuous, prismatic and
        planar joints; ``None`` for fixed and floating joints.
    lower, upper
        Position limits of revolute and prismatic joints (URDF default 0); ``None`` otherwise.
    effort, velocity
        From ``<limit>`` when present, else ``None``.
    mimic
        Name of the joint this one mimics, or ``None``; always ``None`` for fixed joints, whose
        ``<mimic>`` (checked all the same) has no effect (Pinocchio ignores it; talos_arm has
        such joints).
    """

    name: str
    type: str
    parent: str
    child: str
    axis: tuple[float, float, float] | None
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None
    mimic: str | None


@dataclass(frozen=True)
class UrdfSummary:
    """What :func:`validate_urdf` found in a valid URDF.

    Attributes
    ----------
    robot_name
        The ``<robot name>``.
    root_link
        The one link that is no joint's child.
    links
        All link names, parent before child: depth-first, the children of a link ordered by the
        names of their joints (urdfdom keeps joints in a ``std::map``), which is the order in
        which Pinocchio numbers the joints.
    joints
        All joints in the same tree order (the joint of each link but the root).
    """

    robot_name: str
    root_link: str
    links: tuple[str, ...]
    joints: tuple[JointSummary, ...]

    def movable(self) -> tuple[JointSummary, ...]:
        """Return the joints that are not ``fixed``, in tree order."""
        return tuple(joint for joint in self.joints if joint.type != "fixed")


# --------------------------------------------------------------------------------------------------
# XML parsing


def parse_urdf(data: bytes, source: str) -> etree._Element:
    """Parse URDF text strictly.

    No document type declaration (any ``<!DOCTYPE>`` is refused, and with it every entity
    declaration), no entity expansion, no network access, no recovery of broken XML, at most
    :data:`MAX_URDF_BYTES` bytes, and the root element must be ``<robot>``.

    Parameters
    ----------
    data
        The file's bytes (a ``str`` is encoded as UTF-8).
    source
        Where the text comes from (file name), used in error messages.

    Returns
    -------
    lxml.etree._Element
        The ``<robot>`` element.

    Raises
    ------
    ModelError
        Naming ``source`` and, for XML syntax errors, the line.
    """
    if isinstance(data, str):
        data = data.encode("utf-8")
    if not isinstance(data, bytes | bytearray | memoryview):
        raise TypeError(f"parse_urdf expects bytes, got {type(data).__name__}")
    data = bytes(data)
    if len(data) > MAX_URDF_BYTES:
        raise ModelError(
            f"file is {len(data)} bytes, more than the limit of {MAX_URDF_BYTES} bytes "
            "(thesis_ctl.validate.MAX_URDF_BYTES); refused before parsing",
            source=source,
        )
    if any(marker in data for marker in _DOCTYPE):
        raise _doctype_error(source)
    parser = etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        recover=False,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
        collect_ids=False,
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as error:
        raise _syntax_error(error, source) from None
    if root is None:  # pragma: no cover - lxml raises on empty documents
        raise ModelError("empty document", source=source)
    docinfo = root.getroottree().docinfo
    if docinfo.doctype or docinfo.internalDTD is not None or docinfo.externalDTD is not None:
        raise _doctype_error(source)
    if root.tag != "robot":
        raise ModelError(
            f"root element is <{_tag_name(root)}>, a URDF's root element must be <robot>",
            source=source,
            element=f"line {root.sourceline}",
        )
    return root


def _doctype_error(source: str) -> ModelError:
    return ModelError(
        "a document type declaration (<!DOCTYPE ...>) is not allowed: URDF needs no DTD, and "
        "DTD entities (billion laughs, external files) are refused",
        source=source,
    )


def _syntax_error(error: etree.XMLSyntaxError, source: str) -> ModelError:
    message = re.sub(r", line \d+, column \d+$", "", error.msg or str(error))
    line = error.lineno
    hint = ""
    undeclared = _UNDECLARED_PREFIX.match(message)
    if undeclared and "is not defined" in message:
        prefix = undeclared.group(1)
        uri = _KNOWN_NAMESPACES.get(prefix, "<namespace URI>")
        hint = f'; declare the prefix on <robot>, e.g. <robot xmlns:{prefix}="{uri}" ...>'
    return ModelError(
        f"malformed XML: {message}{hint}",
        source=source,
        element=f"line {line}" if line else None,
    )


def _tag_name(element: etree._Element) -> str:
    if not isinstance(element.tag, str):
        return "?"
    return etree.QName(element).localname


# --------------------------------------------------------------------------------------------------
# Reading attributes


class _Where:
    """An element of the file, for error messages: ``source: element: message (line n)``."""

    def __init__(self, source: str, element: str, node: etree._Element | None = None):
        self.source = source
        self.element = element
        self.line = node.sourceline if node is not None else None

    def sub(self, node: etree._Element, path: str) -> _Where:
        return _Where(self.source, f"{self.element} {path}", node)

    def error(self, message: str) -> ModelError:
        if self.line:
            message = f"{message} (line {self.line})"
        return ModelError(message, source=self.source, element=self.element)


def _one_child(parent: etree._Element, tag: str, where: _Where) -> etree._Element | None:
    """The ``<tag>`` child of ``parent`` if there is one; more than one is an error."""
    found = parent.findall(tag)
    if len(found) > 1:
        raise where.error(
            f"<{tag}> appears {len(found)} times (lines "
            f"{', '.join(str(node.sourceline) for node in found)}); URDF allows one"
        )
    return found[0] if found else None


def _parse_number(text: str, what: str, where: _Where) -> float:
    text = text.strip()
    if _NON_FINITE.fullmatch(text):
        raise where.error(f"{what} is {text!r}: every number must be finite")
    if not _NUMBER.fullmatch(text):
        raise where.error(f"{what} = {text!r} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise where.error(f"{what} = {text!r} overflows to {value}: every number must be finite")
    return value


def _scalar(
    node: etree._Element, attribute: str, where: _Where, default: float | None = None
) -> float | None:
    """Attribute ``attribute`` of ``node`` as a finite float, or ``default`` when absent."""
    text = node.get(attribute)
    if text is None:
        return default
    return _parse_number(text, f"attribute {attribute!r}", where)


def _required_scalar(node: etree._Element, attribute: str, where: _Where) -> float:
    value = _scalar(node, attribute, where)
    if value is None:
        raise where.error(f"attribute {attribute!r} missing")
    return value


def _vector3(
    node: etree._Element, attribute: str, where: _Where, default: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Attribute ``attribute`` of ``node`` as three finite floats, or ``default`` when absent."""
    text = node.get(attribute)
    if text is None:
        return default
    parts = text.split()
    if len(parts) != 3:
        raise where.error(
            f"attribute {attribute!r} = {text!r} has {len(parts)} components, expected 3"
        )
    x, y, z = (
        _parse_number(part, f"attribute {attribute!r} component {i + 1}", where)
        for i, part in enumerate(parts)
    )
    return (x, y, z)


def _origin(parent: etree._Element, where: _Where) -> tuple[np.ndarray, np.ndarray]:
    """The ``<origin xyz rpy>`` of ``parent`` (default identity), checked."""
    node = _one_child(parent, "origin", where)
    if node is None:
        return np.zeros(3), np.zeros(3)
    at = where.sub(node, "<origin>")
    xyz = _vector3(node, "xyz", at, (0.0, 0.0, 0.0))
    rpy = _vector3(node, "rpy", at, (0.0, 0.0, 0.0))
    return np.array(xyz), np.array(rpy)


def _name(node: etree._Element, kind: str, source: str) -> str:
    name = node.get("name")
    if name is None or not name.strip():
        raise ModelError(
            f"<{kind}> without a name (line {node.sourceline})", source=source, element=f"<{kind}>"
        )
    return name


# --------------------------------------------------------------------------------------------------
# Structure


@dataclass(frozen=True)
class _RawJoint:
    name: str
    type: str
    parent: str
    child: str
    node: etree._Element


def _check_sizes(root: etree._Element, source: str) -> tuple[list, list]:
    links = root.findall("link")
    joints = root.findall("joint")
    for kind, found in (("link", links), ("joint", joints)):
        if len(found) > MAX_LINKS:
            raise ModelError(
                f"{len(found)} <{kind}> elements, more than the limit of {MAX_LINKS} "
                "(thesis_ctl.validate.MAX_LINKS); Pinocchio's parser crashes on very long chains",
                source=source,
                element="<robot>",
            )
    return links, joints


def _unique_names(nodes: list, kind: str, source: str) -> dict[str, etree._Element]:
    by_name: dict[str, etree._Element] = {}
    for node in nodes:
        name = _name(node, kind, source)
        if name in by_name:
            raise ModelError(
                f"duplicate {kind} name: defined on lines {by_name[name].sourceline} "
                f"and {node.sourceline}",
                source=source,
                element=f"{kind} {name!r}",
            )
        by_name[name] = node
    return by_name


def _link_reference(node: etree._Element, tag: str, links: dict, where: _Where) -> str:
    ref = _one_child(node, tag, where)
    if ref is None:
        raise where.error(f"<{tag}> missing")
    name = ref.get("link")
    if name is None:
        raise where.sub(ref, f"<{tag}>").error("attribute 'link' missing")
    if name not in links:
        raise where.sub(ref, f"<{tag}>").error(f"{tag} link {name!r} does not exist")
    return name


def _raw_joint(name: str, node: etree._Element, links: dict, source: str) -> _RawJoint:
    where = _Where(source, f"joint {name!r}", node)
    joint_type = node.get("type")
    if joint_type is None:
        raise where.error("attribute 'type' missing")
    if joint_type not in JOINT_TYPES:
        raise where.error(
            f"unknown joint type {joint_type!r} (known: {', '.join(sorted(JOINT_TYPES))})"
        )
    parent = _link_reference(node, "parent", links, where)
    child = _link_reference(node, "child", links, where)
    if parent == child:
        raise where.error(f"parent and child are the same link {parent!r}")
    return _RawJoint(name, joint_type, parent, child, node)


def _loop_through(start: str, parent_joint: dict[str, _RawJoint]) -> list[_RawJoint]:
    """Follow parent joints from ``start`` until a link repeats; return the joints of the loop."""
    seen: dict[str, int] = {}
    path: list[_RawJoint] = []
    link = start
    while link not in seen:
        seen[link] = len(path)
        joint = parent_joint[link]
        path.append(joint)
        link = joint.parent
    return path[seen[link] :]


def _loop_message(loop: list[_RawJoint]) -> str:
    chain = " -> ".join([repr(loop[-1].child), *(repr(j.parent) for j in reversed(loop))])
    names = ", ".join(repr(j.name) for j in reversed(loop))
    return f"the joints {names} form a loop (links {chain}); a URDF must be a tree"


def _tree_order(
    links: dict[str, etree._Element], joints: list[_RawJoint], source: str
) -> tuple[str, list[str], dict[str, _RawJoint]]:
    """Check that the joints make one tree over all links; return root, link order, parent map."""
    parent_joint: dict[str, _RawJoint] = {}
    for joint in joints:
        if joint.child in parent_joint:
            first = parent_joint[joint.child]
            raise ModelError(
                f"link has two parents: it is the child of joint {first.name!r} "
                f"(parent {first.parent!r}) and of joint {joint.name!r} (parent {joint.parent!r})",
                source=source,
                element=f"link {joint.child!r}",
            )
        parent_joint[joint.child] = joint
    roots = [name for name in links if name not in parent_joint]
    if not roots:
        loop = _loop_through(next(iter(links)), parent_joint)
        raise ModelError(f"no root link: {_loop_message(loop)}", source=source, element="<robot>")
    if len(roots) > 1:
        raise ModelError(
            f"{len(roots)} root links (links that are no joint's child): "
            f"{', '.join(repr(r) for r in roots)}; a URDF has exactly one, connect the others "
            "with joints",
            source=source,
            element="<robot>",
        )
    children: dict[str, list[str]] = {name: [] for name in links}
    for joint in sorted(joints, key=lambda j: j.name):  # urdfdom's std::map order, as Pinocchio
        children[joint.parent].append(joint.child)
    order: list[str] = []
    stack = [(roots[0], 0)]
    while stack:
        link, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ModelError(
                f"the kinematic tree is more than {MAX_DEPTH} joints deep here "
                "(thesis_ctl.validate.MAX_DEPTH); Pinocchio's recursive parser would overflow "
                "the stack",
                source=source,
                element=f"link {link!r}",
            )
        order.append(link)
        stack.extend((child, depth + 1) for child in reversed(children[link]))
    if len(order) < len(links):
        reached = set(order)
        stranded = next(name for name in links if name not in reached)
        loop = _loop_through(stranded, parent_joint)
        raise ModelError(
            f"not reachable from the root link {roots[0]!r}: {_loop_message(loop)}",
            source=source,
            element=f"link {stranded!r}",
        )
    return roots[0], order, parent_joint


# --------------------------------------------------------------------------------------------------
# Joints


def _joint_summary(joint: _RawJoint, joints: dict[str, _RawJoint], source: str) -> JointSummary:
    node = joint.node
    where = _Where(source, f"joint {joint.name!r}", node)
    _origin(node, where)
    axis = _joint_axis(node, joint.type, where)
    lower, upper, effort, velocity = _joint_limits(node, joint.type, where)
    _check_dynamics(node, where)
    _check_optional_numbers(node, "calibration", ("rising", "falling"), where)
    _check_safety_controller(node, where)
    mimic = _joint_mimic(node, joint, joints, where)
    if joint.type == "fixed":
        mimic = None  # checked, but a fixed joint follows nothing (Pinocchio ignores it too)
    return JointSummary(
        name=joint.name,
        type=joint.type,
        parent=joint.parent,
        child=joint.child,
        axis=axis,
        lower=lower,
        upper=upper,
        effort=effort,
        velocity=velocity,
        mimic=mimic,
    )


def _joint_axis(
    node: etree._Element, joint_type: str, where: _Where
) -> tuple[float, float, float] | None:
    axis_node = _one_child(node, "axis", where)
    if axis_node is None:
        axis = (1.0, 0.0, 0.0)
    else:
        at = where.sub(axis_node, "<axis>")
        if axis_node.get("xyz") is None:
            raise at.error("attribute 'xyz' missing")
        axis = _vector3(axis_node, "xyz", at, (1.0, 0.0, 0.0))
        if joint_type in _AXIS_TYPES and math.hypot(*axis) < _AXIS_MIN_NORM:
            raise at.error(f"axis xyz = {axis_node.get('xyz')!r} is zero; it must be a direction")
    return axis if joint_type in _AXIS_TYPES else None


def _joint_limits(
    node: etree._Element, joint_type: str, where: _Where
) -> tuple[float | None, float | None, float | None, float | None]:
    limit = _one_child(node, "limit", where)
    if limit is None:
        if joint_type in _LIMITED_TYPES:
            raise where.error(f"<limit> missing: a {joint_type} joint requires one")
        return None, None, None, None
    at = where.sub(limit, "<limit>")
    lower = _scalar(limit, "lower", at, default=0.0)
    upper = _scalar(limit, "upper", at, default=0.0)
    effort = _required_scalar(limit, "effort", at)
    velocity = _required_scalar(limit, "velocity", at)
    if effort < 0:
        raise at.error(f"effort = {effort:g} is negative; the effort limit must be >= 0")
    if velocity < 0:
        raise at.error(f"velocity = {velocity:g} is negative; the velocity limit must be >= 0")
    if joint_type not in _LIMITED_TYPES:
        return None, None, effort, velocity
    assert lower is not None and upper is not None  # both have a default
    if lower > upper:
        raise at.error(f"lower = {lower:g} > upper = {upper:g}")
    return lower, upper, effort, velocity


def _check_dynamics(node: etree._Element, where: _Where) -> None:
    dynamics = _one_child(node, "dynamics", where)
    if dynamics is None:
        return
    at = where.sub(dynamics, "<dynamics>")
    if dynamics.get("damping") is None and dynamics.get("friction") is None:
        raise at.error("neither 'damping' nor 'friction' given (urdfdom requires one)")
    for attribute in ("damping", "friction"):
        value = _scalar(dynamics, attribute, at)
        if value is not None and value < 0:
            raise at.error(f"{attribute} = {value:g} is negative; it must be >= 0")


def _check_optional_numbers(
    node: etree._Element, tag: str, attributes: Sequence[str], where: _Where
) -> None:
    child = _one_child(node, tag, where)
    if child is None:
        return
    at = where.sub(child, f"<{tag}>")
    for attribute in attributes:
        _scalar(child, attribute, at)


def _check_safety_controller(node: etree._Element, where: _Where) -> None:
    safety = _one_child(node, "safety_controller", where)
    if safety is None:
        return
    at = where.sub(safety, "<safety_controller>")
    _required_scalar(safety, "k_velocity", at)
    for attribute in ("soft_lower_limit", "soft_upper_limit", "k_position"):
        _scalar(safety, attribute, at)


def _joint_mimic(
    node: etree._Element, joint: _RawJoint, joints: dict[str, _RawJoint], where: _Where
) -> str | None:
    mimic = _one_child(node, "mimic", where)
    if mimic is None:
        return None
    at = where.sub(mimic, "<mimic>")
    target = mimic.get("joint")
    if target is None:
        raise at.error("attribute 'joint' missing")
    if target not in joints:
        raise at.error(f"mimicked joint {target!r} does not exist")
    if target == joint.name:
        raise at.error("a joint cannot mimic itself")
    _scalar(mimic, "multiplier", at)
    _scalar(mimic, "offset", at)
    return target


# --------------------------------------------------------------------------------------------------
# Links and inertia


def _welded_links(
    order: list[str], parent_joint: dict[str, _RawJoint], locked: frozenset[str]
) -> set[str]:
    """Links rigidly attached to the world: the root and every link reached from it through
    fixed (or locked) joints only."""
    welded = {order[0]}
    for link in order[1:]:  # parents come first
        joint = parent_joint[link]
        if joint.parent in welded and (joint.type == "fixed" or joint.name in locked):
            welded.add(link)
    return welded


def _lock_hint(joints: Sequence[str]) -> str:
    names = list(joints)
    return (
        f"lock the joint(s) moving it: load_robot(..., lock_joints={names!r}) or "
        f"--lock-joints {','.join(names)}"
    )


def _link_mass(
    name: str,
    node: etree._Element,
    source: str,
    *,
    welded: bool = False,
) -> float:
    """Check a link's numbers and its inertial; return its mass (0 without ``<inertial>``).

    A zero-mass inertial with non-zero inertia is refused on a moving link; on a link ``welded``
    to the world (through fixed or locked joints) it cannot affect the dynamics and only warns."""
    where = _Where(source, f"link {name!r}", node)
    for tag in ("visual", "collision"):
        for shape in node.findall(tag):
            _origin(shape, where.sub(shape, f"<{tag}>"))
    inertial = _one_child(node, "inertial", where)
    if inertial is None:
        return 0.0
    at = where.sub(inertial, "<inertial>")
    _origin(inertial, at)
    mass_node = _one_child(inertial, "mass", at)
    inertia_node = _one_child(inertial, "inertia", at)
    if mass_node is None:
        raise at.error("<mass> missing: an <inertial> needs <mass> and <inertia>")
    if inertia_node is None:
        raise at.error("<inertia> missing: an <inertial> needs <mass> and <inertia>")
    mass_at = where.sub(mass_node, "<inertial>/<mass>")
    mass = _required_scalar(mass_node, "value", mass_at)
    if mass < 0:
        raise mass_at.error(f"mass = {mass:g} kg is negative")
    inertia_at = where.sub(inertia_node, "<inertial>/<inertia>")
    inertia = _inertia_tensor(inertia_node, inertia_at)
    if mass == 0 and np.any(inertia != 0):
        if welded:
            warnings.warn(
                f"{source}: link {name!r}: mass 0 with non-zero inertia (line "
                f"{inertia_node.sourceline}) ignored: the link is rigidly attached to the "
                "world, so it cannot affect the dynamics",
                ModelWarning,
                stacklevel=4,
            )
            return 0.0
        raise inertia_at.error(
            "mass is 0 but the inertia is not zero on a moving link; a massless body has no "
            "rotational inertia (give it a mass, or zero inertia, or drop the <inertial>; "
            "only a link rigidly attached to the world may carry such an inertial)"
        )
    _check_inertia(mass, inertia, inertia_at)
    return mass


def _inertia_tensor(node: etree._Element, where: _Where) -> np.ndarray:
    values = {}
    for attribute in _INERTIA_ATTRIBUTES:
        if node.get(attribute) is None:
            raise where.error(f"attribute {attribute!r} missing")
        values[attribute] = _required_scalar(node, attribute, where)
    ixx, ixy, ixz, iyy, iyz, izz = (values[a] for a in _INERTIA_ATTRIBUTES)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _check_inertia(mass: float, inertia: np.ndarray, where: _Where) -> None:
    """Physical consistency of a rigid body (mass, rotational inertia about the centre of mass).

    The pseudo-inertia ``J = [[Σ + m c cᵀ, m c], [m cᵀ, m]]`` with ``Σ = ½ tr(I) 1 − I`` is positive
    semi-definite iff ``m ≥ 0`` and ``Σ`` is (Schur complement), i.e. iff the principal moments
    ``λ`` of ``I`` satisfy the triangle inequalities ``λ_i + λ_j ≥ λ_k``, which imply ``λ ≥ 0``.
    The eigenvalues are rotation invariant, so the ``<origin>`` of the ``<inertial>`` plays no role.
    """
    if mass == 0:
        if np.any(inertia != 0):
            raise where.error(
                "mass is 0 but the inertia is not zero; a massless body has no rotational "
                "inertia (give it a mass, or zero inertia, or drop the <inertial>)"
            )
        return
    scale = float(np.max(np.abs(inertia)))
    if scale == 0:
        return  # a point mass
    moments = np.linalg.eigvalsh(inertia / scale)  # scaled: no overflow for huge entries
    trace = float(moments.sum())
    tolerance = INERTIA_RTOL * abs(trace) + INERTIA_ATOL / scale
    moments_text = ", ".join(f"{m * scale:.6g}" for m in moments)
    if moments[0] < -tolerance:
        raise where.error(
            f"inertia tensor is not positive semi-definite: principal moments ({moments_text}) "
            "kg m²; the inertia is not physically consistent"
        )
    sigma = 0.5 * trace - moments  # eigenvalues of Σ, in the order of the moments
    k = int(np.argmin(sigma))
    if sigma[k] < -tolerance:
        i, j = (n for n in range(3) if n != k)
        raise where.error(
            f"principal moments ({moments_text}) kg m² violate the triangle inequality "
            f"{moments[i] * scale:.6g} + {moments[j] * scale:.6g} >= {moments[k] * scale:.6g}; "
            "the inertia is not physically consistent (its pseudo-inertia is not positive "
            "semi-definite)"
        )


def _check_moving_mass(
    order: list[str],
    parent_joint: dict[str, _RawJoint],
    masses: dict[str, float],
    locked: frozenset[str],
    source: str,
) -> None:
    """Every movable, unlocked joint must move a subtree of positive mass (else M is singular)."""
    subtree_mass = dict(masses)
    subtree_links: dict[str, list[str]] = {name: [name] for name in order}
    for link in reversed(order[1:]):
        parent = parent_joint[link].parent
        subtree_mass[parent] += subtree_mass[link]
        if len(subtree_links[parent]) < 4:
            subtree_links[parent].extend(subtree_links[link][: 4 - len(subtree_links[parent])])
    massless = [
        link
        for link in order[1:]
        if parent_joint[link].type != "fixed"
        and parent_joint[link].name not in locked
        and subtree_mass[link] <= 0
    ]
    if massless:
        link = massless[0]
        joint = parent_joint[link]
        moved = ", ".join(repr(n) for n in subtree_links[link][:3])
        if len(subtree_links[link]) > 3:
            moved += ", ..."
        to_lock = [parent_joint[k].name for k in massless]  # every massless moving joint
        raise ModelError(
            f"massless moving body: the {joint.type} joint moves links {moved} whose total "
            "mass is 0, which makes the mass matrix M(q) singular; give the child link an "
            f"<inertial>, make the joint fixed, or {_lock_hint(to_lock)}",
            source=source,
            element=f"joint {joint.name!r}",
        )


# --------------------------------------------------------------------------------------------------
# Elements


def _check_elements(root: etree._Element, source: str) -> None:
    """Unknown child elements of robot, link, joint, inertial, visual, collision.

    A near-miss of a known element (``<inertail>``, ``<orgin>``) is a :class:`ModelError` naming
    the line and the element it resembles: urdfdom would silently drop it. Other un-namespaced
    unknown elements give one :class:`ModelWarning` per (parent kind, tag) — URDF allows
    extensions; namespaced ones (``drake:...``) and the known extension blocks pass.
    """
    unknown: dict[tuple[str, str], list[int]] = {}

    def visit(node: etree._Element, kind: str, where: str) -> None:
        known = KNOWN_ELEMENTS[kind]
        for child in node:
            if not isinstance(child.tag, str) or child.tag.startswith("{"):
                continue  # comments, processing instructions, namespaced extensions
            tag = child.tag
            if tag in known:
                if kind == "robot" and tag in ("link", "joint"):
                    name = child.get("name")
                    visit(child, tag, f"{tag} {name!r}")
                elif kind == "link" and tag in ("inertial", "visual", "collision"):
                    visit(child, tag, f"{where} <{tag}>")
                continue
            if tag in _TOLERATED_ELEMENTS.get(kind, ()):
                continue
            close = difflib.get_close_matches(
                tag.lower(), sorted(known), n=1, cutoff=NEAR_MISS_CUTOFF
            )
            if close:
                raise ModelError(
                    f"unknown element <{tag}> (line {child.sourceline}) in <{kind}>; did you "
                    f"mean <{close[0]}>? A misspelled element would be silently ignored "
                    f"(known children of <{kind}>: {', '.join(sorted(known))})",
                    source=source,
                    element=where,
                )
            unknown.setdefault((kind, tag), []).append(child.sourceline or 0)

    visit(root, "robot", "<robot>")
    for (kind, tag), lines in unknown.items():
        shown = ", ".join(str(n) for n in lines[:5]) + (", ..." if len(lines) > 5 else "")
        warnings.warn(
            f"{source}: unknown element <{tag}> in <{kind}> ignored ({len(lines)}x, line "
            f"{shown}); URDF allows extensions, but check the spelling",
            ModelWarning,
            stacklevel=3,
        )


def _check_not_xacro(root: etree._Element, source: str) -> None:
    """Refuse an unexpanded xacro file: any element in a xacro namespace (ROS writes three URIs,
    ``http://www.ros.org/wiki/xacro``, ``http://ros.org/wiki/xacro``, ``http://wiki.ros.org/xacro``;
    all end in ``/xacro``). urdfdom drops such elements silently, so an unexpanded file loads as
    whatever plain URDF is left, often no joint at all."""
    found = [
        el
        for el in root.iter()
        if isinstance(el.tag, str)
        and el.tag.startswith("{")
        and el.tag[1:].split("}", 1)[0].rstrip("/").endswith("/xacro")
    ]
    if found:
        first = found[0]
        more = f" and {len(found) - 1} more xacro element(s)" if len(found) > 1 else ""
        raise ModelError(
            f"unexpanded xacro: <xacro:{etree.QName(first).localname}> (line "
            f"{first.sourceline}){more}; expand it first, e.g. `xacro FILE.urdf.xacro > "
            "FILE.urdf` (xacro is on PyPI)",
            source=source,
        )


# --------------------------------------------------------------------------------------------------
# validate_urdf


def validate_urdf(
    root: etree._Element, source: str, *, lock_joints: Collection[str] = ()
) -> UrdfSummary:
    """Check a parsed URDF: structure, numbers and physical consistency.

    Structure: a named ``<robot>`` (``version``, if given, 1.x); link and joint names present
    and unique (and top-level ``<material>`` names); joint types known; each joint's parent and
    child exist; each link has at most one parent; exactly one root; every link reachable (no
    loops); at most :data:`MAX_LINKS` links and joints and :data:`MAX_DEPTH` levels; at most one
    of each singular sub-element (``<origin>``, ``<axis>``, ``<limit>``, ``<inertial>``, ...).

    Numbers: every number read (origins of joints, inertials, visuals and collisions; axes;
    limits; dynamics; calibration; safety controller; mimic; mass; inertia) finite, 3-vectors
    with 3 components; revolute and prismatic joints have ``<limit>`` (``effort`` and
    ``velocity`` required, ``lower``/``upper`` default 0) with ``lower <= upper``; effort,
    velocity, damping and friction ``>= 0``; axes non-zero.

    Elements: an unknown child of ``robot``, ``link``, ``joint``, ``inertial``, ``visual`` or
    ``collision`` that is a near-miss of a known one (:data:`KNOWN_ELEMENTS`,
    :data:`NEAR_MISS_CUTOFF`) is refused with the line and the element it resembles; other
    un-namespaced unknown elements warn (:class:`ModelWarning`).

    Inertials: complete (``<mass>`` and all six ``<inertia>`` entries); mass ``>= 0``; zero mass
    only with zero inertia, except on a link rigidly attached to the world (through fixed or
    locked joints), where a non-zero inertia cannot matter and warns; principal moments within
    the triangle inequalities, i.e. the pseudo-inertia positive semi-definite (tolerance
    :data:`INERTIA_RTOL` · trace + :data:`INERTIA_ATOL`); every movable joint moves a subtree of
    positive total mass (the refusal lists the joints to lock). A mimicked joint must exist and
    differ from the mimicking one.

    Floating, planar and mimic joints are reported, not refused; ``<transmission>``,
    ``<gazebo>``, ``<material>`` contents and geometry are not checked; namespaced extension
    elements are ignored. ``docs/validation.md`` lists every rule.

    Parameters
    ----------
    root
        The ``<robot>`` element returned by :func:`parse_urdf`.
    source
        The file name, used in error messages.
    lock_joints
        Joints the caller will lock (remove from the model): the massless-moving-body check treats
        them as fixed, so a published gripper with massless fingers can be loaded with its fingers
        locked. Every name must be a joint of the file.

    Returns
    -------
    UrdfSummary

    Raises
    ------
    ModelError
        Naming ``source``, the element and what is wrong (first problem found).
    """
    if not isinstance(root.tag, str) or root.tag != "robot":
        raise ModelError(
            f"root element is <{_tag_name(root)}>, a URDF's root element must be <robot>",
            source=source,
        )
    robot_name = root.get("name")
    if robot_name is None or not robot_name.strip():
        raise ModelError("<robot> has no name attribute", source=source, element="<robot>")
    version = root.get("version")
    if version is not None and not _URDF_VERSION.fullmatch(version):
        raise ModelError(
            f"URDF version {version!r} is not supported; only 1.x (e.g. '1.0')",
            source=source,
            element="<robot>",
        )
    link_nodes, joint_nodes = _check_sizes(root, source)
    _check_not_xacro(root, source)
    _check_elements(root, source)
    if not link_nodes:
        raise ModelError("no <link>: a URDF needs at least one", source=source, element="<robot>")
    links = _unique_names(link_nodes, "link", source)
    joint_by_name = _unique_names(joint_nodes, "joint", source)
    _unique_names([m for m in root.findall("material") if m.get("name")], "material", source)
    raw = {name: _raw_joint(name, node, links, source) for name, node in joint_by_name.items()}
    unknown = [name for name in lock_joints if name not in raw]
    if unknown:
        raise ModelError(
            f"lock_joints names joints that do not exist: {', '.join(map(repr, unknown))}",
            source=source,
        )
    root_link, order, parent_joint = _tree_order(links, list(raw.values()), source)
    summaries = {name: _joint_summary(joint, raw, source) for name, joint in raw.items()}
    locked = frozenset(lock_joints)
    welded = _welded_links(order, parent_joint, locked)
    masses = {name: _link_mass(name, links[name], source, welded=name in welded) for name in order}
    _check_moving_mass(order, parent_joint, masses, locked, source)
    return UrdfSummary(
        robot_name=robot_name,
        root_link=root_link,
        links=tuple(order),
        joints=tuple(summaries[parent_joint[link].name] for link in order[1:]),
    )


# --------------------------------------------------------------------------------------------------
# Mesh paths


def check_mesh_path(filename: str, urdf_dir: Path, package_dirs: Sequence[Path] = ()) -> Path:
    """Resolve a ``<mesh filename=...>`` and refuse it if it leaves the allowed folders.

    ``package://pkg/rest`` resolves, as in Pinocchio, to ``d/pkg/rest`` for each ``d`` in
    ``package_dirs`` (or to ``d/rest`` when ``d`` is itself named ``pkg``) and must stay inside that
    package root. A relative path resolves against ``urdf_dir``; ``file://`` URIs and absolute paths
    are taken as they are. Those must stay inside ``urdf_dir`` or one of ``package_dirs``. Symbolic
    links are followed before the check, so a link pointing out is refused. Whether the file exists
    is not checked (for ``package://``, the first package root where it exists wins).

    Parameters
    ----------
    filename
        The ``filename`` attribute of a ``<mesh>``.
    urdf_dir
        Folder of the URDF file.
    package_dirs
        Folders that hold packages (Pinocchio's ``package_dirs``).

    Returns
    -------
    pathlib.Path
        The resolved, absolute path.

    Raises
    ------
    ModelError
        If the path is empty, uses another URI scheme, or resolves outside the allowed folders;
        ``element`` names the mesh, ``source`` is left to the caller (``None``).
    """
    where = f"<mesh filename={filename!r}>"
    if not filename or not filename.strip() or "\x00" in filename:
        raise ModelError("mesh filename is empty or contains a NUL character", element=where)
    try:
        base = Path(urdf_dir).resolve()
        roots = [Path(d).resolve() for d in package_dirs]
        scheme, separator, rest = filename.partition("://")
        if separator and scheme.lower() == "package":
            return _package_path(rest, roots, where)
        if separator and scheme.lower() != "file":
            raise ModelError(
                f"URI scheme {scheme!r}:// is not allowed; use a relative path, file:// or "
                "package://",
                element=where,
            )
        if separator:
            rest = unquote(rest[len("localhost") :] if rest.startswith("localhost/") else rest)
        path = Path(rest if separator else filename)
        resolved = (path if path.is_absolute() else base / path).resolve()
    except (OSError, RuntimeError, ValueError) as error:
        raise ModelError(f"cannot resolve the mesh path: {error}", element=where) from None
    if any(resolved.is_relative_to(root) for root in (base, *roots)):
        return resolved
    allowed = ", ".join(str(root) for root in (base, *roots))
    raise ModelError(
        f"resolves to {resolved}, outside the URDF's folder and the declared package directories "
        f"({allowed}); path traversal refused",
        element=where,
    )


def _package_path(rest: str, package_dirs: list[Path], where: str) -> Path:
    package, _, relative = rest.lstrip("/").partition("/")  # package:///pkg/x, as Pinocchio
    if not package or not relative:
        raise ModelError("a package:// URI needs a package name and a path", element=where)
    if not package_dirs:
        raise ModelError(
            f"package {package!r}: no package directories declared to resolve package://",
            element=where,
        )
    candidates = []
    for directory in package_dirs:
        root = directory if directory.name == package else (directory / package).resolve()
        path = (root / unquote(relative)).resolve()
        if not path.is_relative_to(root):
            raise ModelError(
                f"resolves to {path}, outside its package root {root}; path traversal refused",
                element=where,
            )
        candidates.append(path)
    return next((path for path in candidates if path.exists()), candidates[0])


# --------------------------------------------------------------------------------------------------
# Pinocchio model


def validate_model(
    model: pinocchio.Model, source: str, *, n_configs: int = 5, seed: int = 0
) -> None:
    """Check a built Pinocchio model numerically.

    Each body's inertia must be physically consistent (same test and tolerance as the URDF
    check); then, at ``n_configs`` configurations within the joint limits (the neutral one
    clipped into the limits, then uniform random ones from a generator seeded with ``seed``;
    infinite limits clipped to ``[-pi, pi]``), the mass matrix ``M(q)`` (``pin.crba``,
    symmetrised) must be finite and positive definite (Cholesky), and ``pin.aba`` must be finite
    with zero torque and velocity and with random torque and velocity.

    Parameters
    ----------
    model
        The Pinocchio model.
    source
        Where the model comes from, for error messages.
    n_configs
        Number of configurations tried (at least 1).
    seed
        Seed of the random configurations, velocities and torques.

    Raises
    ------
    ModelError
        Naming ``source``, the body or configuration and what is wrong.
    """
    import pinocchio as pin

    _check_body_inertias(model, source)
    if model.nv == 0:
        return
    data = model.createData()
    rng = np.random.default_rng(seed)
    for q in _configurations(model, source, max(1, n_configs), rng):
        mass_matrix = pin.crba(model, data, q)
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        where = f"at q = {np.array2string(q, precision=4, max_line_width=10_000)}"
        if not np.all(np.isfinite(mass_matrix)):
            raise ModelError(f"mass matrix M(q) is not finite {where}", source=source)
        try:
            np.linalg.cholesky(mass_matrix)
        except np.linalg.LinAlgError:
            smallest = np.linalg.eigvalsh(mass_matrix)[0]
            raise ModelError(
                f"mass matrix M(q) is not positive definite {where} "
                f"(smallest eigenvalue {smallest:.3g})",
                source=source,
            ) from None
        tests = (
            ("zero torque and velocity", np.zeros(model.nv), np.zeros(model.nv)),
            (
                "random torque and velocity",
                rng.standard_normal(model.nv),
                rng.standard_normal(model.nv),
            ),
        )
        for label, v, tau in tests:
            try:
                a = pin.aba(model, data, q, v, tau)
            except RuntimeError as error:
                raise ModelError(f"pin.aba failed {where}: {error}", source=source) from None
            if not np.all(np.isfinite(a)):
                raise ModelError(
                    f"forward dynamics pin.aba is not finite {where} with {label}", source=source
                )


def _check_body_inertias(model: pinocchio.Model, source: str) -> None:
    for joint_id in range(1, model.njoints):
        inertia = model.inertias[joint_id]
        where = _Where(source, f"joint {model.names[joint_id]!r} body inertia")
        mass = float(inertia.mass)
        rotational = np.asarray(inertia.inertia, dtype=float)
        lever = np.asarray(inertia.lever, dtype=float)
        if not (
            math.isfinite(mass) and np.all(np.isfinite(rotational)) and np.all(np.isfinite(lever))
        ):
            raise where.error("mass, centre of mass or inertia is not finite")
        if mass < 0:
            raise where.error(f"mass = {mass:g} kg is negative")
        _check_inertia(mass, rotational, where)


def _configurations(
    model: pinocchio.Model, source: str, count: int, rng: np.random.Generator
) -> list[np.ndarray]:
    import pinocchio as pin

    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    lower[~np.isfinite(lower) | (lower < -1e300)] = -math.pi
    upper[~np.isfinite(upper) | (upper > 1e300)] = math.pi
    if np.any(lower > upper):
        index = int(np.argmax(lower > upper))
        raise ModelError(
            f"position limits: lower {lower[index]:g} > upper {upper[index]:g} at q[{index}]",
            source=source,
        )
    neutral = np.clip(pin.neutral(model), lower, upper)
    configurations = [neutral]
    configurations += [
        lower + rng.uniform(size=model.nq) * (upper - lower) for _ in range(count - 1)
    ]
    return [pin.normalize(model, q) for q in configurations]
