"""Tests of thesis_ctl.validate: broken-URDF corpus, mesh paths, model checks, real arms, fuzzing.

Every broken case is the valid corpus arm with one hand-made defect, and asserts the specific error
(a distinctive part of the message, and ``source``/``element``), so a check that silently stops
working, or fires for the wrong reason, fails here.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.urdf_corpus import (
    ARM,
    ARM_JOINTS,
    ARM_LINKS,
    GRIPPER_ARM,
    chain,
    edit,
    insert_before_end,
    mutate,
)
from thesis_ctl.errors import ModelError
from thesis_ctl.validate import (
    INERTIA_RTOL,
    MAX_DEPTH,
    MAX_LINKS,
    MAX_URDF_BYTES,
    JointSummary,
    UrdfSummary,
    check_mesh_path,
    parse_urdf,
    validate_model,
    validate_urdf,
)

SRC = "urdf/arm3.urdf"


def check(text: str | bytes, **kwargs) -> UrdfSummary:
    """parse_urdf then validate_urdf, as the loader does."""
    data = text.encode() if isinstance(text, str) else text
    return validate_urdf(parse_urdf(data, SRC), SRC, **kwargs)


def refused(text: str | bytes, match: str, *, element: str | None = None, **kwargs) -> ModelError:
    """Assert that ``text`` is refused with a message matching ``match`` (and the element)."""
    with pytest.raises(ModelError, match=match) as info:
        check(text, **kwargs)
    error = info.value
    assert error.source == SRC
    assert str(error).startswith(SRC + ": ")
    if element is not None:
        assert error.element == element
    return error


def inertia(ixx, iyy, izz, ixy=0, ixz=0, iyz=0) -> str:
    return f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>'


LINK2_INERTIA = inertia("0.0005", "0.0055", "0.0055")


# --------------------------------------------------------------------------------------------------
# The valid corpus arms and the summary


def test_arm_summary_is_exactly_the_hand_written_one():
    summary = check(ARM)
    assert summary.robot_name == "arm3"
    assert summary.root_link == "base_link"
    assert summary.links == ARM_LINKS
    assert tuple(j.name for j in summary.joints) == ARM_JOINTS
    assert summary.joints[0] == JointSummary(
        name="joint1",
        type="revolute",
        parent="base_link",
        child="link1",
        axis=(0.0, 0.0, 1.0),
        lower=-2.9,
        upper=2.9,
        effort=40.0,
        velocity=2.0,
        mimic=None,
    )
    assert summary.joints[2].type == "prismatic"
    assert (summary.joints[2].lower, summary.joints[2].upper) == (0.0, 0.1)
    tool = summary.joints[3]
    assert (tool.type, tool.axis, tool.lower, tool.effort) == ("fixed", None, None, None)
    assert tuple(j.name for j in summary.movable()) == ("joint1", "joint2", "joint3")


def test_gripper_arm_reports_continuous_and_mimic():
    summary = check(GRIPPER_ARM)
    joints = {j.name: j for j in summary.joints}
    shoulder = joints["shoulder"]
    assert (shoulder.type, shoulder.lower, shoulder.upper) == ("continuous", None, None)
    assert (shoulder.effort, shoulder.velocity) == (30.0, 3.0)
    assert joints["finger2_joint"].mimic == "finger1_joint"
    assert joints["finger1_joint"].mimic is None


def test_summary_order_is_pinocchios_joint_order_on_a_branching_tree():
    # Two branches declared in reverse alphabetical order: urdfdom orders children by joint name.
    text = insert_before_end(
        '<joint name="zeta" type="revolute"><parent link="link1"/><child link="side_b"/>'
        '<limit effort="1" velocity="1"/></joint>'
        '<link name="side_b"><inertial><mass value="1"/>' + inertia(1, 1, 1) + "</inertial></link>"
        '<joint name="alpha" type="revolute"><parent link="link1"/><child link="side_a"/>'
        '<limit effort="1" velocity="1"/></joint>'
        '<link name="side_a"><inertial><mass value="1"/>' + inertia(1, 1, 1) + "</inertial></link>"
    )
    summary = check(text)
    model = pin.buildModelFromXML(text)
    assert [j.name for j in summary.movable()] == list(model.names)[1:]
    assert summary.links.index("side_a") < summary.links.index("side_b")


@pytest.mark.parametrize("joint_type", ["floating", "planar"])
def test_floating_and_planar_joints_are_reported_not_refused(joint_type):
    summary = check(edit('name="joint3" type="prismatic"', f'name="joint3" type="{joint_type}"'))
    assert summary.joints[2].type == joint_type
    assert summary.joints[2].lower is None
    assert summary.joints[2] in summary.movable()


def test_declared_namespace_extension_is_accepted():
    assert check(ARM).robot_name == "arm3"  # ARM carries <drake:rotor_inertia> in <transmission>


def test_str_input_is_accepted_like_bytes():
    assert parse_urdf(ARM, SRC).get("name") == "arm3"


# --------------------------------------------------------------------------------------------------
# Strict XML


def test_malformed_xml_names_the_line():
    text = edit('<link name="link2">', '<link name="link2"><unclosed>')
    error = refused(text, "malformed XML: Opening and ending tag mismatch")
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if "<unclosed>" in ln)
    assert error.element is not None
    assert int(error.element.removeprefix("line ")) > line  # libxml2 reports where it noticed


@pytest.mark.parametrize(
    "prolog",
    [
        "<!DOCTYPE robot>",
        '<!DOCTYPE robot [<!ENTITY mass "1.0">]>',
        '<!DOCTYPE robot SYSTEM "http://example.org/robot.dtd">',
        '<!DOCTYPE robot [<!ENTITY passwd SYSTEM "file:///etc/passwd">]>',
        '<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;">'
        '<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">]>',
    ],
    ids=["doctype", "entity", "external-dtd", "external-entity", "billion-laughs"],
)
def test_any_doctype_is_refused(prolog):
    text = edit('<?xml version="1.0"?>\n', f'<?xml version="1.0"?>\n{prolog}\n')
    refused(text, r"document type declaration \(<!DOCTYPE")


def test_doctype_in_utf16_is_refused():
    text = "<!DOCTYPE robot [<!ENTITY a 'x'>]>" + ARM.split("\n", 1)[1]
    refused(text.encode("utf-16"), "document type declaration")


def test_undefined_entity_reference_is_refused():
    refused(edit('value="1.5"', 'value="&mass;"'), "malformed XML: Entity 'mass' not defined")


def test_undeclared_namespace_prefix_suggests_the_declaration():
    text = edit(' xmlns:drake="http://drake.mit.edu"', "")
    error = refused(text, "Namespace prefix drake on rotor_inertia is not defined")
    assert 'xmlns:drake="http://drake.mit.edu"' in str(error)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "Document is empty"),
        ("<sdf version='1.6'><model name='m'/></sdf>", "root element is <sdf>"),
        ('<robot name="a"><link name="l"/></robot><robot name="b"/>', "Extra content"),
        ("<robot><link name='l'/></robot>", "<robot> has no name"),
        ('<robot name="r" version="2.0"><link name="l"/></robot>', "version '2.0'"),
        ('<robot name="r"></robot>', "no <link>"),
    ],
    ids=["empty", "not-robot", "two-robots", "no-name", "version", "no-link"],
)
def test_document_level_errors(text, match):
    refused(text, match)


def test_deeply_nested_xml_is_refused():
    data = b'<robot name="r">' + b"<a>" * 300 + b"</a>" * 300 + b"</robot>"
    refused(data, "Excessive depth in document: 256", element="line 1")


def test_oversized_file_is_refused_before_parsing():
    data = b'<robot name="big">' + b" " * MAX_URDF_BYTES + b"</robot>"
    refused(data, f"more than the limit of {MAX_URDF_BYTES} bytes")


# --------------------------------------------------------------------------------------------------
# Tree structure


def test_missing_child_link():
    refused(
        edit('<child link="link2"/>', '<child link="link9"/>'),
        "child link 'link9' does not exist",
        element="joint 'joint2' <child>",
    )


def test_missing_parent_element():
    refused(edit('<parent link="link2"/>', ""), "<parent> missing", element="joint 'joint3'")


def test_duplicate_link():
    text = insert_before_end('<link name="link2"/>')
    refused(text, "duplicate link name: defined on lines", element="link 'link2'")


def test_duplicate_joint():
    text = insert_before_end(
        '<joint name="joint2" type="fixed"><parent link="tool0"/><child link="x"/></joint>'
        '<link name="x"/>'
    )
    refused(text, "duplicate joint name", element="joint 'joint2'")


def test_duplicate_top_level_material():
    text = insert_before_end('<material name="m"/><material name="m"/>')
    refused(text, "duplicate material name", element="material 'm'")


def test_link_with_two_parents():
    text = insert_before_end(
        '<joint name="extra" type="fixed"><parent link="link1"/><child link="link3"/></joint>'
    )
    refused(text, "two parents: .* joint 'joint3' .* joint 'extra'", element="link 'link3'")


def test_loop_through_the_root_leaves_no_root():
    text = insert_before_end(
        '<joint name="back" type="fixed"><parent link="tool0"/><child link="base_link"/></joint>'
    )
    refused(text, "no root link: the joints .*'back'.* form a loop", element="<robot>")


def test_loop_off_the_tree_is_unreachable():
    text = insert_before_end(
        '<link name="a"/><link name="b"/>'
        '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
        '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>'
    )
    error = refused(text, "not reachable from the root link 'base_link'")
    assert "'ab'" in str(error) and "'ba'" in str(error) and "form a loop" in str(error)
    assert error.element in ("link 'a'", "link 'b'")


def test_joint_from_a_link_to_itself():
    refused(
        edit('<child link="tool0"/>', '<child link="link3"/>'),
        "parent and child are the same link 'link3'",
        element="joint 'tool_joint'",
    )


def test_two_roots():
    refused(insert_before_end('<link name="floating_piece"/>'), "2 root links.*'floating_piece'")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('<link name="tool0"/>', "<link/>", "<link> without a name"),
        ('name="joint3" type="prismatic"', 'type="prismatic"', "<joint> without a name"),
        ('name="joint3" type="prismatic"', 'name="joint3" type="slider"', "unknown joint type"),
        ('name="joint3" type="prismatic"', 'name="joint3"', "attribute 'type' missing"),
    ],
    ids=["link-no-name", "joint-no-name", "unknown-type", "no-type"],
)
def test_names_and_types(old, new, match):
    refused(edit(old, new), match)


def test_chain_of_10000_links_is_refused_before_pinocchio(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("Pinocchio's parser must not be reached")

    monkeypatch.setattr(pin, "buildModelFromXML", forbidden)
    monkeypatch.setattr(pin, "buildModelFromUrdf", forbidden)
    error = refused(chain(10_000), f"10000 <link> elements, more than the limit of {MAX_LINKS}")
    assert error.element == "<robot>"


def test_deep_chain_is_refused_and_the_deepest_allowed_builds():
    refused(chain(MAX_DEPTH + 2), f"more than {MAX_DEPTH} joints deep", element="link 'l65'")
    text = chain(MAX_DEPTH + 1)  # MAX_DEPTH joints
    summary = check(text)
    assert len(summary.movable()) == MAX_DEPTH
    assert pin.buildModelFromXML(text).nq == MAX_DEPTH


def test_wide_tree_at_the_link_limit_is_accepted():
    inertial = '<inertial><mass value="1"/>' + inertia(1, 1, 1) + "</inertial>"
    parts = ['<robot name="star">', f'<link name="hub">{inertial}</link>']
    for i in range(1, MAX_LINKS):
        parts.append(
            f'<joint name="j{i}" type="revolute"><parent link="hub"/><child link="l{i}"/>'
            f'<limit effort="1" velocity="1"/></joint><link name="l{i}">{inertial}</link>'
        )
    summary = check("".join([*parts, "</robot>"]))
    assert len(summary.links) == MAX_LINKS


# --------------------------------------------------------------------------------------------------
# Numbers


J2_ORIGIN = "joint 'joint2' <origin>"
LINK1_MASS = "link 'link1' <inertial>/<mass>"
AXIS1 = '<axis xyz="0 0 1"/>\n    <limit lower="-2.9"'
COLLISION_ORIGIN = '<origin xyz="0 0 0.15" rpy="0 0 0"/>\n      <geometry>'


@pytest.mark.parametrize(
    ("old", "new", "match", "element"),
    [
        ('xyz="0 0 0.3"', 'xyz="0 nan 0.3"', "'xyz' component 2 is 'nan'", J2_ORIGIN),
        ('rpy="1.5707963 0 0"', 'rpy="inf 0 0"', "component 1 is 'inf'", J2_ORIGIN),
        ('xyz="0 0 0.3"', 'xyz="0 0 1e999"', "overflows to inf", J2_ORIGIN),
        ('xyz="0 0 0.3"', 'xyz="0 0"', "has 2 components, expected 3", J2_ORIGIN),
        ('xyz="0 0 0.3"', 'xyz="0 0 0.3 1"', "has 4 components", J2_ORIGIN),
        ('xyz="0 0 0.3"', 'xyz="0 0 0,3"', "'0,3' is not a number", J2_ORIGIN),
        ('value="1.5"', 'value="-inf"', "'value' is '-inf'", LINK1_MASS),
        ('value="1.5"', 'value="heavy"', "'heavy' is not a number", LINK1_MASS),
        ('value="1.5"', 'value=""', "'' is not a number", LINK1_MASS),
        ('iyy="0.012"', 'iyy="NaN"', "'iyy' is 'NaN'", "link 'link1' <inertial>/<inertia>"),
        ('upper="2.9"', 'upper="nan"', "'upper' is 'nan'", "joint 'joint1' <limit>"),
        ('effort="40"', 'effort="0x28"', "'0x28' is not a number", "joint 'joint1' <limit>"),
        ('damping="0.1"', 'damping="inf"', "'damping' is 'inf'", "joint 'joint1' <dynamics>"),
        (AXIS1, AXIS1.replace("0 0 1", "0 0 nan"), "component 3 is 'nan'", "joint 'joint1' <axis>"),
        (COLLISION_ORIGIN, COLLISION_ORIGIN.replace('rpy="0 0 0"', 'rpy="0 0 nan"'),
         "'rpy' component 3 is 'nan'", "link 'link1' <collision> <origin>"),
    ],
    ids=[
        "nan-origin", "inf-rpy", "overflow", "arity-2", "arity-4", "comma", "mass-inf",
        "mass-garbage", "mass-empty", "inertia-nan", "limit-nan", "hex", "damping-inf",
        "axis-nan", "collision-origin-nan",
    ],
)  # fmt: skip
def test_every_number_is_finite_with_three_components(old, new, match, element):
    refused(edit(old, new), match, element=element)


def test_calibration_safety_and_mimic_numbers_are_checked():
    refused(
        edit('<calibration rising="0.0"/>', '<calibration rising="nan"/>', GRIPPER_ARM),
        "'rising' is 'nan'",
        element="joint 'shoulder' <calibration>",
    )
    refused(
        edit(' k_velocity="1"', "", GRIPPER_ARM),
        "'k_velocity' missing",
        element="joint 'shoulder' <safety_controller>",
    )
    refused(
        edit('multiplier="1"', 'multiplier="inf"', GRIPPER_ARM),
        "'multiplier' is 'inf'",
        element="joint 'finger2_joint' <mimic>",
    )


@pytest.mark.parametrize(
    ("old", "new", "match", "element"),
    [
        ('lower="-2.0" upper="2.0"', 'lower="2.0" upper="-2.0"', "lower = 2 > upper = -2",
         "joint 'joint2' <limit>"),
        ('effort="20"', 'effort="-20"', "effort = -20 is negative", "joint 'joint2' <limit>"),
        ('velocity="0.5"', 'velocity="-0.5"', "velocity = -0.5 is negative",
         "joint 'joint3' <limit>"),
        ('effort="20" velocity="2.0"', 'velocity="2.0"', "'effort' missing",
         "joint 'joint2' <limit>"),
        ('<limit lower="0" upper="0.1" effort="100" velocity="0.5"/>', "",
         "<limit> missing: a prismatic joint requires one", "joint 'joint3'"),
        ('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>', "axis xyz = '0 0 0' is zero",
         "joint 'joint3' <axis>"),
        ('<axis xyz="1 0 0"/>', '<axis xyz="1e-300 0 0"/>', "is zero", "joint 'joint3' <axis>"),
        ('<axis xyz="1 0 0"/>', "<axis/>", "'xyz' missing", "joint 'joint3' <axis>"),
        ('damping="0.1"', 'damping="-0.1"', "damping = -0.1 is negative",
         "joint 'joint1' <dynamics>"),
        ('<dynamics damping="0.1" friction="0.05"/>', "<dynamics/>",
         "neither 'damping' nor 'friction'", "joint 'joint1' <dynamics>"),
        ('<axis xyz="1 0 0"/>', '<axis xyz="1 0 0"/><axis xyz="0 1 0"/>',
         "<axis> appears 2 times", "joint 'joint3'"),
    ],
    ids=[
        "lower>upper", "negative-effort", "negative-velocity", "no-effort", "no-limit",
        "zero-axis", "tiny-axis", "axis-without-xyz", "negative-damping", "empty-dynamics",
        "two-axes",
    ],
)  # fmt: skip
def test_joint_limits_and_axes(old, new, match, element):
    refused(edit(old, new), match, element=element)


def test_limits_default_to_zero_and_equal_limits_are_allowed():
    joint = check(edit('lower="0" upper="0.1" ', "")).joints[2]
    assert (joint.lower, joint.upper) == (0.0, 0.0)


def test_zero_axis_on_a_fixed_joint_is_harmless():
    text = edit(
        '<origin xyz="0.05 0 0" rpy="0 0 0"/>', '<origin xyz="0.05 0 0"/><axis xyz="0 0 0"/>'
    )
    assert check(text).joints[3].axis is None


# --------------------------------------------------------------------------------------------------
# Inertials


def test_incomplete_inertia_names_the_missing_attribute():
    error = refused(
        edit(LINK2_INERTIA, LINK2_INERTIA.replace(' iyz="0"', "")),
        "attribute 'iyz' missing",
        element="link 'link2' <inertial>/<inertia>",
    )
    assert str(error).startswith(
        f"{SRC}: link 'link2' <inertial>/<inertia>: attribute 'iyz' missing"
    )


def test_inertial_without_mass_or_inertia():
    refused(edit('<mass value="1.0"/>', ""), "<mass> missing", element="link 'link2' <inertial>")
    refused(edit(LINK2_INERTIA, ""), "<inertia> missing", element="link 'link2' <inertial>")


def test_negative_mass():
    refused(
        edit('<mass value="1.0"/>', '<mass value="-1.0"/>'),
        "mass = -1 kg is negative",
        element="link 'link2' <inertial>/<mass>",
    )


def test_zero_mass_with_nonzero_inertia():
    refused(
        edit('<mass value="0.5"/>', '<mass value="0"/>'),
        "mass is 0 but the inertia is not zero",
        element="link 'link3' <inertial>/<inertia>",
    )


def test_zero_mass_with_zero_inertia_on_a_fixed_link_is_fine():
    text = edit(
        '<link name="tool0"/>',
        '<link name="tool0"><inertial><mass value="0"/>' + inertia(0, 0, 0) + "</inertial></link>",
    )
    assert check(text).links[-1] == "tool0"


def test_massless_moving_body():
    link3 = ARM[ARM.index('<link name="link3">') : ARM.index('<joint name="tool_joint"')]
    text = edit(link3, '<link name="link3"/>\n  ')
    refused(text, "massless moving body: the prismatic joint moves links 'link3', 'tool0'",
            element="joint 'joint3'")  # fmt: skip
    assert check(text, lock_joints=["joint3"]).joints[2].name == "joint3"


def test_massless_link_moved_together_with_a_massive_child_is_fine():
    link2 = ARM[ARM.index('<link name="link2">') : ARM.index('<joint name="joint3"')]
    assert check(edit(link2, '<link name="link2"/>\n  ')).links[2] == "link2"


def test_lock_joints_must_name_joints():
    refused(ARM, "lock_joints names joints that do not exist: 'nope'", lock_joints=["nope"])


@pytest.mark.parametrize(
    ("moments", "match"),
    [
        (("0.001", "0.001", "0.01"), "violate the triangle inequality 0.001 \\+ 0.001 >= 0.01"),
        (("-0.001", "0.006", "0.006"), "not positive semi-definite: principal moments \\(-0.001"),
    ],
    ids=["triangle", "negative-moment"],
)
def test_non_physical_inertia(moments, match):
    refused(
        edit(LINK2_INERTIA, inertia(*moments)), match, element="link 'link2' <inertial>/<inertia>"
    )


def test_rotated_inertia_violating_the_triangle_inequality_is_found():
    # diag(1, 1, 3) rotated by 45° about x: off-diagonal entries hide the principal moments.
    rotation = pin.rpy.rpyToMatrix(np.pi / 4, 0, 0)
    tensor = rotation @ np.diag([1.0, 1.0, 3.0]) @ rotation.T
    text = edit(
        LINK2_INERTIA,
        inertia(tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]),
    )
    refused(text, "triangle inequality", element="link 'link2' <inertial>/<inertia>")


def test_inertia_tolerance_boundary():
    # A flat plate (izz = ixx + iyy) printed with rounding passes; 1 % over does not.
    ixx, iyy = 0.0005, 0.0050
    within = (ixx + iyy) * (1 + INERTIA_RTOL)  # violation = rtol·(sum)/2 < rtol·trace
    beyond = (ixx + iyy) * 1.01
    assert check(edit(LINK2_INERTIA, inertia(ixx, iyy, within))).robot_name == "arm3"
    refused(edit(LINK2_INERTIA, inertia(ixx, iyy, beyond)), "triangle inequality")


def test_point_mass_and_rod_are_physical():
    assert check(edit(LINK2_INERTIA, inertia(0, 0, 0))).robot_name == "arm3"
    assert check(edit(LINK2_INERTIA, inertia(0, "0.0055", "0.0055"))).robot_name == "arm3"


def test_two_inertials_are_refused():
    text = edit("</inertial>\n  </link>\n  <joint name=\"joint3\"",
                "</inertial><inertial/>\n  </link>\n  <joint name=\"joint3\"")  # fmt: skip
    refused(text, "<inertial> appears 2 times", element="link 'link2'")


# --------------------------------------------------------------------------------------------------
# Mimic


def test_mimic_of_a_missing_joint():
    refused(
        edit('joint="finger1_joint"', 'joint="finger3_joint"', GRIPPER_ARM),
        "mimicked joint 'finger3_joint' does not exist",
        element="joint 'finger2_joint' <mimic>",
    )


def test_mimic_of_itself_and_without_target():
    refused(
        edit('joint="finger1_joint"', 'joint="finger2_joint"', GRIPPER_ARM),
        "cannot mimic itself",
    )
    refused(edit('joint="finger1_joint" ', "", GRIPPER_ARM), "'joint' missing")


def test_mimic_on_a_fixed_joint_is_checked_but_not_reported():
    # talos_arm has fixed joints carrying <mimic>; Pinocchio ignores them, so the summary does.
    text = edit(
        '<origin xyz="0.05 0 0" rpy="0 0 0"/>',
        '<origin xyz="0.05 0 0" rpy="0 0 0"/><mimic joint="joint1"/>',
    )
    assert check(text).joints[3].mimic is None
    refused(text.replace('mimic joint="joint1"', 'mimic joint="joint9"'), "'joint9' does not exist")


# --------------------------------------------------------------------------------------------------
# Mesh paths


@pytest.fixture
def mesh_tree(tmp_path: Path) -> dict[str, Path]:
    """robot/urdf/arm.urdf with robot/urdf/meshes/a.stl, and packages/gripper_arm/meshes/b.stl."""
    urdf_dir = tmp_path / "robot" / "urdf"
    (urdf_dir / "meshes").mkdir(parents=True)
    (urdf_dir / "meshes" / "a.stl").write_text("solid a")
    packages = tmp_path / "packages"
    (packages / "gripper_arm" / "meshes").mkdir(parents=True)
    (packages / "gripper_arm" / "meshes" / "b.stl").write_text("solid b")
    (packages / "other").mkdir()
    secret = tmp_path / "secret.txt"
    secret.write_text("secret")
    return {"urdf_dir": urdf_dir, "packages": packages, "secret": secret, "tmp": tmp_path}


def test_mesh_paths_inside_are_resolved(mesh_tree):
    urdf_dir, packages = mesh_tree["urdf_dir"], mesh_tree["packages"]
    expected_a = (urdf_dir / "meshes" / "a.stl").resolve()
    expected_b = (packages / "gripper_arm" / "meshes" / "b.stl").resolve()
    assert check_mesh_path("meshes/a.stl", urdf_dir) == expected_a
    assert check_mesh_path("./meshes/../meshes/a.stl", urdf_dir) == expected_a
    assert check_mesh_path(str(expected_a), urdf_dir) == expected_a
    assert check_mesh_path(f"file://{expected_a}", urdf_dir) == expected_a
    assert check_mesh_path(f"file://localhost{expected_a}", urdf_dir) == expected_a
    pkg = "package://gripper_arm/meshes/b.stl"
    assert check_mesh_path(pkg, urdf_dir, [packages]) == expected_b
    assert check_mesh_path(pkg.replace("//", "///"), urdf_dir, [packages]) == expected_b
    assert check_mesh_path(pkg, urdf_dir, [packages / "gripper_arm"]) == expected_b


@pytest.mark.parametrize(
    ("filename", "match"),
    [
        ("../../etc/passwd", "outside the URDF's folder"),
        ("meshes/../../../secret.txt", "outside the URDF's folder"),
        ("/etc/passwd", "outside the URDF's folder"),
        ("file:///etc/passwd", "outside the URDF's folder"),
        ("file://%2Fetc%2Fpasswd", "outside the URDF's folder"),
        ("package://gripper_arm/../../secret.txt", "outside its package root"),
        ("package://gripper_arm/../other/x.stl", "outside its package root"),
        ("http://example.org/mesh.stl", "URI scheme 'http'"),
        ("package://gripper_arm", "needs a package name and a path"),
        ("", "empty"),
        ("meshes/a\x00.stl", "NUL"),
    ],
)
def test_mesh_path_traversal_is_refused(mesh_tree, filename, match):
    with pytest.raises(ModelError, match=match) as info:
        check_mesh_path(filename, mesh_tree["urdf_dir"], [mesh_tree["packages"]])
    assert info.value.element == f"<mesh filename={filename!r}>"


def test_package_uri_needs_a_declared_package_dir(mesh_tree):
    with pytest.raises(ModelError, match="no package directories declared"):
        check_mesh_path("package://gripper_arm/meshes/b.stl", mesh_tree["urdf_dir"])


def test_symlink_pointing_out_is_refused(mesh_tree):
    link = mesh_tree["urdf_dir"] / "meshes" / "evil.stl"
    try:
        link.symlink_to(mesh_tree["secret"])
    except OSError:  # pragma: no cover - platforms without symlinks
        pytest.skip("symlinks not available")
    with pytest.raises(ModelError, match="outside the URDF's folder"):
        check_mesh_path("meshes/evil.stl", mesh_tree["urdf_dir"])


# --------------------------------------------------------------------------------------------------
# validate_model


def two_link_model(mass2: float = 1.0, inertia2=(0.01, 0.01, 0.01), lever2=(0.3, 0, 0)):
    """A 2R arm built by code; body 2 as given (Pinocchio accepts any numbers here)."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(
        j1, pin.Inertia(2.0, np.array([0.4, 0, 0]), np.diag([0.01, 0.05, 0.06])), pin.SE3.Identity()
    )
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([1.0, 0, 0])), "j2")
    body = pin.Inertia(1.0, np.array(lever2, dtype=float), np.diag(inertia2))
    body.mass = mass2  # set programmatically: Pinocchio does not check it
    model.appendBodyToJoint(j2, body, pin.SE3.Identity())
    model.lowerPositionLimit = -np.pi * np.ones(2)
    model.upperPositionLimit = np.pi * np.ones(2)
    return model


def test_validate_model_accepts_a_good_model_and_the_corpus_arms():
    validate_model(two_link_model(), "two_link")
    validate_model(pin.buildModelFromXML(ARM), SRC)
    validate_model(pin.buildModelFromXML(GRIPPER_ARM), SRC)  # continuous joint: nq = 5, nv = 4


def test_validate_model_catches_negative_mass():
    with pytest.raises(ModelError, match="mass = -1 kg is negative") as info:
        validate_model(two_link_model(mass2=-1.0), "two_link")
    assert info.value.element == "joint 'j2' body inertia"


def test_validate_model_catches_non_physical_inertia():
    with pytest.raises(ModelError, match="triangle inequality"):
        validate_model(two_link_model(inertia2=(0.001, 0.001, 0.01)), "two_link")


def test_validate_model_catches_a_singular_mass_matrix():
    # A point mass on joint 2's axis (y through the joint origin): consistent, but moves nothing.
    model = two_link_model(inertia2=(0, 0, 0), lever2=(0, 0.3, 0))
    with pytest.raises(ModelError, match="M\\(q\\) is not positive definite at q = ") as info:
        validate_model(model, "two_link")
    assert info.value.source == "two_link"
    data = model.createData()  # independent check: the column of joint 2 is zero
    assert np.allclose(pin.crba(model, data, np.zeros(2))[:, 1], 0)


def test_validate_model_catches_inverted_limits():
    model = two_link_model()
    model.lowerPositionLimit = np.array([1.0, -1.0])
    model.upperPositionLimit = np.array([-1.0, 1.0])
    with pytest.raises(ModelError, match="lower 1 > upper -1 at q\\[0\\]"):
        validate_model(model, "two_link")


def test_validate_model_with_unbounded_limits():
    model = two_link_model()
    model.lowerPositionLimit = -np.inf * np.ones(2)
    model.upperPositionLimit = np.full(2, np.finfo(float).max)
    validate_model(model, "two_link", n_configs=3, seed=4)


# --------------------------------------------------------------------------------------------------
# Real arms from example-robot-data


def erd_urdf(name: str) -> tuple[Path, Path]:
    """(URDF path, package dir) of an example-robot-data robot.

    The package dir holds ``example-robot-data/``, which the files' ``package://`` URIs name.
    """
    from example_robot_data.robots_loader import ROBOTS, UR3Loader, getModelPath

    # example-robot-data-loaders 5.0.0 maps "ur3" to UR5Loader (a UR5 file): use UR3's own.
    loader = UR3Loader if name == "ur3" else ROBOTS[name]
    robots = Path(getModelPath(loader.path)).resolve()  # .../share/example-robot-data/robots
    return robots / loader.path / loader.urdf_subpath / loader.urdf_filename, robots.parents[1]


REAL_ARMS = [
    "ur3", "ur3_gripper", "ur3_limited", "ur5", "ur5_gripper", "ur5_limited", "ur10",
    "ur10_limited", "panda", "panda_collision", "kinova", "z1", "xarm7", "so100", "so101",
    "bravo7_no_ee", "double_pendulum", "double_pendulum_continuous", "double_pendulum_simple",
    "asr_twodof", "finger_edu", "talos_arm", "baxter", "tiago_pro", "alex_nub_hands",
    "alex_sake_hands",
]  # fmt: skip


@pytest.mark.parametrize("name", REAL_ARMS)
def test_real_arm_validates_cleanly(name):
    pytest.importorskip("example_robot_data")
    path, share = erd_urdf(name)
    root = parse_urdf(path.read_bytes(), str(path))
    summary = validate_urdf(root, str(path))
    model = pin.buildModelFromUrdf(str(path))
    assert [j.name for j in summary.movable()] == list(model.names)[1:]  # Pinocchio's order
    validate_model(model, str(path))
    for mesh in root.iter("mesh"):
        resolved = check_mesh_path(mesh.get("filename"), path.parent, [share])
        assert resolved.is_file()
        assert resolved.is_relative_to(share / "example-robot-data")


def test_panda_reports_its_mimic_finger():
    pytest.importorskip("example_robot_data")
    path, _ = erd_urdf("panda")
    joints = {j.name: j for j in validate_urdf(parse_urdf(path.read_bytes(), "p"), "p").joints}
    assert joints["panda_finger_joint2"].mimic == "panda_finger_joint1"


def test_ur3_is_the_ur3_file():
    # example-robot-data-loaders maps "ur3" to the UR5 file; the real UR3 weighs ~11 kg, a UR5 18.
    pytest.importorskip("example_robot_data")
    total = {}
    for name in ("ur3", "ur5"):
        path, _ = erd_urdf(name)
        validate_urdf(parse_urdf(path.read_bytes(), name), name)
        total[name] = sum(y.mass for y in pin.buildModelFromUrdf(str(path)).inertias)
    assert total["ur3"] == pytest.approx(10.63, abs=0.01)
    assert total["ur5"] > 18


def test_bravo7_gripper_has_massless_fingers_and_loads_with_them_locked():
    pytest.importorskip("example_robot_data")
    path, _ = erd_urdf("bravo7_gripper")
    root = parse_urdf(path.read_bytes(), str(path))
    with pytest.raises(ModelError, match="massless moving body") as info:
        validate_urdf(root, str(path))
    assert info.value.element == "joint 'bravo_finger1_joint'"
    # Independent truth: Pinocchio's M(q) of the published file is singular (aba gives NaN).
    model = pin.buildModelFromUrdf(str(path))
    mass_matrix = pin.crba(model, model.createData(), pin.neutral(model))
    assert np.linalg.eigvalsh(np.triu(mass_matrix) + np.triu(mass_matrix, 1).T)[0] < 1e-12
    fingers = ["bravo_finger1_joint", "bravo_finger2_joint"]
    assert len(validate_urdf(root, str(path), lock_joints=fingers).movable()) == 8


@pytest.mark.parametrize(
    ("name", "element", "match"),
    [
        ("tiago", "link 'base_antenna_left_link' <inertial>/<inertia>", "principal moments \\(-3"),
        ("allegro_left_hand", "link 'link_3.0' <inertial>/<inertia>", "triangle inequality"),
        ("alex_psyonic_hands", "joint 'Left_index_q2' <mimic>", "'index_q1' does not exist"),
    ],
)
def test_published_defects_are_reported(name, element, match):
    pytest.importorskip("example_robot_data")
    path, _ = erd_urdf(name)
    root = parse_urdf(path.read_bytes(), str(path))
    with pytest.raises(ModelError, match=match) as info:
        validate_urdf(root, str(path))
    assert info.value.element == element
    # Independent truth from the raw file.
    tag, what = element.split(" ")[0], element.split("'")[1]
    node = next(n for n in root.findall(tag) if n.get("name") == what)
    if tag == "joint":
        target = node.find("mimic").get("joint")
        assert target not in {j.get("name") for j in root.findall("joint")}
    else:
        values = {k: float(v) for k, v in node.find("inertial/inertia").attrib.items()}
        moments = np.linalg.eigvalsh(
            [
                [values["ixx"], values["ixy"], values["ixz"]],
                [values["ixy"], values["iyy"], values["iyz"]],
                [values["ixz"], values["iyz"], values["izz"]],
            ]
        )
        worst = min(moments.sum() - 2 * moments) / 2  # min eigenvalue of Σ
        assert worst < -0.02 * moments.sum()  # far beyond rounding


# --------------------------------------------------------------------------------------------------
# Fuzzing: never a crash, only a valid result or a ModelError

OPERATION = st.tuples(
    st.sampled_from(["delete", "duplicate", "drop_attribute", "number", "swap_name", "truncate"]),
    st.integers(0, 10**6),
    st.integers(0, 10**6),
    st.integers(0, 10**6),
)
MUTATED_URDF = st.builds(
    mutate, st.sampled_from([ARM, GRIPPER_ARM]), st.lists(OPERATION, min_size=1, max_size=3)
)
FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(text=MUTATED_URDF)
def test_fuzz_validate_never_crashes(text):
    try:
        summary = check(text)
    except ModelError as error:
        assert error.source == SRC
        return
    # Whatever passes must build in Pinocchio, and the model check may only raise ModelError.
    model = pin.buildModelFromXML(text)
    assert [j.name for j in summary.movable()] == list(model.names)[1:]
    try:
        validate_model(model, SRC, n_configs=2)
    except ModelError:
        pass


def _load_robot():
    try:
        import thesis_ctl

        return thesis_ctl.load_robot
    except AttributeError:
        pass
    loading = pytest.importorskip(
        "thesis_ctl.loading", reason="the loader (thesis_ctl.load_robot) is not written yet"
    )
    return loading.load_robot


@FUZZ
@given(text=MUTATED_URDF)
def test_fuzz_load_robot_never_crashes(text):
    load_robot = _load_robot()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.urdf"
        path.write_text(text, encoding="utf-8")
        try:
            robot = load_robot(path)
        except ModelError:
            return
    assert robot.model.nv == robot.model.nq  # the loader's convention: continuous -> revolute


def test_load_robot_refuses_the_10000_link_chain_before_pinocchio(monkeypatch, tmp_path):
    load_robot = _load_robot()

    def forbidden(*args, **kwargs):
        raise AssertionError("Pinocchio's parser must not be reached")

    monkeypatch.setattr(pin, "buildModelFromXML", forbidden)
    monkeypatch.setattr(pin, "buildModelFromUrdf", forbidden)
    path = tmp_path / "chain.urdf"
    path.write_text(chain(10_000))
    with pytest.raises(ModelError, match=f"more than the limit of {MAX_LINKS}"):
        load_robot(os.fspath(path))


# --------------------------------------------------------------------------------------------------
# Strict elements (misspellings refused, extensions warned or accepted)


@pytest.mark.parametrize(
    ("old", "new", "typo", "meant", "element"),
    [
        ("<inertial>\n      <origin xyz=\"0 0 0.15\"", "<inertail>\n      <origin xyz=\"0 0 0.15\"",
         "inertail", "inertial", "link 'link1'"),
        ('<origin xyz="0 0 0.3" rpy="1.5707963 0 0"/>',
         '<orgin xyz="0 0 0.3" rpy="1.5707963 0 0"/>', "orgin", "origin", "joint 'joint2'"),
        ('<mass value="1.5"/>', '<mas value="1.5"/>', "mas", "mass", "link 'link1' <inertial>"),
        ('<geometry><box size="0.05 0.05 0.3"/></geometry>',
         '<geometry><box size="0.05 0.05 0.3"/></geometry><Geometry/>', "Geometry", "geometry",
         "link 'link1' <collision>"),
        ("<link name=\"link2\">", "<link name=\"link2\"><visuals/>", "visuals", "visual",
         "link 'link2'"),
        ('<axis xyz="0 0 1"/>\n    <limit lower="-2.0"',
         '<axes xyz="0 0 1"/>\n    <limit lower="-2.0"', "axes", "axis", "joint 'joint2'"),
    ],
)  # fmt: skip
def test_misspelled_element_is_refused_with_the_line_and_the_suggestion(
    old, new, typo, meant, element
):
    text = edit(old, new)
    if typo == "inertail":
        text = text.replace("</inertial>\n    <collision>", "</inertail>\n    <collision>", 1)
    error = refused(text, f"unknown element <{typo}> .*did you mean <{meant}>", element=element)
    import re

    tag = re.compile(f"<{typo}[ />]")
    line = next(i for i, row in enumerate(text.splitlines(), 1) if tag.search(row))
    assert f"(line {line})" in str(error)


def test_unknown_extension_elements_warn_and_namespaced_and_known_blocks_pass():
    from thesis_ctl.validate import ModelWarning

    text = edit('<link name="link2">', '<link name="link2"><contact><lateral_friction value="1"/>'
                "</contact><drake:proximity_properties/>")  # fmt: skip
    text = insert_before_end(
        '<gazebo reference="link1"><material>Gazebo/Grey</material></gazebo>'
        '<drake:collision_filter_group name="g"/><ros2_control name="x"/>',
        text,
    )
    with pytest.warns(ModelWarning, match=r"unknown element <contact> in <link>.*line \d+") as rec:
        check(text)
    assert len(rec) == 1  # gazebo, drake:*, ros2_control and <contact>'s own children are silent
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check(ARM)  # the clean corpus arm gives no warning at all
        check(insert_before_end('<gazebo><plugin name="p"/></gazebo>'))


@pytest.mark.parametrize(
    "uri",
    ["http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro"],
)
def test_unexpanded_xacro_is_refused_and_a_mere_declaration_passes(uri):
    """urdfdom drops <xacro:...> elements silently (UR's ur.urdf.xacro then loaded as n = 0)."""
    declared = edit('<robot name="arm3"', f'<robot name="arm3" xmlns:xacro="{uri}"')
    check(declared)  # an expanded file that keeps the declaration is fine
    text = insert_before_end(
        '<xacro:include filename="more.xacro"/><xacro:arg name="a"/>', declared
    )
    line = next(i for i, row in enumerate(text.splitlines(), 1) if "<xacro:include" in row)
    refused(
        text,
        rf"unexpanded xacro: <xacro:include> \(line {line}\) and 1 more xacro element.*"
        r"expand it first",
    )


def test_the_issue_typos_on_a_real_ur5():
    """``<inertail>`` in a UR5 link (which dropped 1.377 kg) and ``<orgin>`` in a joint."""
    pytest.importorskip("example_robot_data")
    path, _ = erd_urdf("ur5")
    text = path.read_text()
    i = text.index("<inertial>")
    j = text.index("</inertial>", i)
    bad = text[:i] + "<inertail>" + text[i + 10 : j] + "</inertail>" + text[j + 11 :]
    with pytest.raises(ModelError, match="did you mean <inertial>"):
        validate_urdf(parse_urdf(bad.encode(), "ur5"), "ur5")
    k = text.index("<origin", text.index("<joint"))
    bad = text[:k] + "<orgin" + text[k + 7 :]
    with pytest.raises(ModelError, match="did you mean <origin>"):
        validate_urdf(parse_urdf(bad.encode(), "ur5"), "ur5")


# --------------------------------------------------------------------------------------------------
# Massless links: welded to the world accepted with a warning, moving ones refused with a hint

WELDED = """<link name="world"/>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>"""


def _welded_arm(inertial: str) -> str:
    """The corpus arm on a ``world`` link, with a sensor link welded to the world carrying
    ``inertial``."""
    text = edit('<link name="base_link">', WELDED + '\n  <link name="base_link">')
    return insert_before_end(
        f'<link name="mount">{inertial}</link><joint name="mount_joint" type="fixed">'
        '<parent link="base_link"/><child link="mount"/></joint>', text
    )  # fmt: skip


ZERO_MASS = '<inertial><mass value="0"/>' + inertia("0.001", "0.001", "0.001") + "</inertial>"


def test_zero_mass_link_with_inertia_welded_to_the_world_loads_with_a_warning(tmp_path):
    from thesis_ctl import load_robot
    from thesis_ctl.validate import ModelWarning

    path = tmp_path / "welded.urdf"
    path.write_text(_welded_arm(ZERO_MASS))
    with pytest.warns(ModelWarning, match="link 'mount': mass 0 with non-zero inertia .*ignored"):
        robot = load_robot(path)
    # independent truth: the same arm without that inertial has the same dynamics
    plain = tmp_path / "plain.urdf"
    plain.write_text(_welded_arm(""))
    other = load_robot(plain)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v, a = robot.random_state(rng)
        np.testing.assert_allclose(robot.rnea(q, v, a), other.rnea(q, v, a), atol=1e-12)


def test_zero_mass_link_with_inertia_welded_by_a_locked_joint_warns():
    from thesis_ctl.validate import ModelWarning

    text = edit('<link name="base_link">', WELDED + '\n  <link name="base_link">')
    text = edit('<mass value="1.5"/>', '<mass value="0"/>', text)  # link1, moved by joint1
    refused(text, "mass is 0 but the inertia is not zero on a moving link",
            element="link 'link1' <inertial>/<inertia>")  # fmt: skip
    with pytest.warns(ModelWarning, match="link 'link1'"):
        check(text, lock_joints=["joint1"])


def test_massless_moving_body_says_which_joints_to_lock():
    link3 = ARM[ARM.index('<link name="link3">') : ARM.index('<joint name="tool_joint"')]
    text = edit(link3, '<link name="link3"/>\n  ')
    error = refused(text, "massless moving body", element="joint 'joint3'")
    assert "lock_joints=['joint3']" in str(error) and "--lock-joints joint3" in str(error)
    check(text, lock_joints=["joint3"])  # the suggestion works
