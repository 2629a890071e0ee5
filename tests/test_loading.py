"""load_robot: sources, locking, continuous joints, armature convention, and an independent
cross-check of Pinocchio's kinematics against yourdfpy's parse of the same validated URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from thesis_ctl import ModelError, UnknownNameError, load_robot
from thesis_ctl.loading import bundled_robots, kinematic_tree

ARM = """<?xml version="1.0"?>
<robot name="arm" xmlns:drake="http://drake.mit.edu">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.2 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
  {transmission}
</robot>
"""

TRANSMISSION = """<transmission name="t2"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j2"/><actuator name="m2">
      <drake:rotor_inertia value="{rotor}"/><drake:gear_ratio value="{gear}"/></actuator>
  </transmission>"""


def _write(tmp_path, text, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_continuous_joint_is_an_unbounded_one_angle_revolute(tmp_path):
    r = load_robot(_write(tmp_path, ARM.format(transmission="")))
    assert r.nq == r.nv == 2
    assert r.lower[0] == -np.inf and r.upper[0] == np.inf
    assert (r.lower[1], r.upper[1]) == (-2.0, 2.0)
    assert r.velocity_limit[0] == np.inf and r.velocity_limit[1] == 3.0
    assert r.physical


def test_drake_rotor_inertia_gives_reflected_armature(tmp_path):
    text = ARM.format(transmission=TRANSMISSION.format(rotor=0.002, gear=10.0))
    r = load_robot(_write(tmp_path, text))
    np.testing.assert_allclose(r.model.armature, [0.0, 0.002 * 10.0**2])
    # and the armature is in M: M22 with minus without
    plain = load_robot(_write(tmp_path, ARM.format(transmission=""), "plain.urdf"))
    q = np.array([0.3, -0.7])
    assert r.M(q)[1, 1] - plain.M(q)[1, 1] == pytest.approx(0.2, abs=1e-12)


def test_negative_rotor_inertia_is_refused_unless_admitted(tmp_path):
    text = ARM.format(transmission=TRANSMISSION.format(rotor=-0.001, gear=1.0))
    path = _write(tmp_path, text)
    with pytest.raises(ModelError, match="negative drake:rotor_inertia"):
        load_robot(path)
    r = load_robot(path, allow_negative_armature=True)
    assert r.model.armature[1] == -0.001 and not r.physical


def test_transmission_naming_an_unknown_joint(tmp_path):
    bad = TRANSMISSION.format(rotor=0.1, gear=1.0).replace('joint name="j2"', 'joint name="j9"')
    with pytest.raises(ModelError, match="'j9'"):
        load_robot(_write(tmp_path, ARM.format(transmission=bad)))


def test_unknown_name_lists_close_matches():
    with pytest.raises(UnknownNameError, match="ur5"):
        load_robot("ur55")


def test_missing_file():
    with pytest.raises(ModelError, match="no such URDF file"):
        load_robot("/nonexistent/robot.urdf")


def test_floating_base_name_is_refused():
    with pytest.raises(ModelError, match="fixed-base"):
        load_robot("solo12")


def test_panda_fingers_locked_by_default_and_mimic_refused_otherwise():
    r = load_robot("panda")
    assert r.n == 7 and set(r.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    with pytest.raises(ModelError, match="mimic joint"):
        load_robot("panda", lock_joints=[])
    with pytest.raises(ModelError, match="do not exist"):
        load_robot("panda", lock_joints=["panda_finger_joint3"])


def test_ur3_is_the_ur3():
    """example-robot-data-loaders 5.0.0 maps "ur3" to the UR5 file; we load the UR3's."""
    ur3, ur5 = load_robot("ur3"), load_robot("ur5")
    mass = [sum(r.model.inertias[j].mass for j in range(1, 7)) for r in (ur3, ur5)]
    assert mass[0] < 0.6 * mass[1]


def test_bundled_arms_are_listed_and_load():
    names = set(bundled_robots())
    assert {"thesis_3dof", "thesis_2dof_payload", "thesis_2dof_vertical"} <= names
    for name in names:
        assert load_robot(name).n in (2, 3)


def _pin_link_pose(robot, link, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(link)].homogeneous


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova", "thesis_3dof", "thesis_2dof_payload"])
def test_pinocchio_kinematics_match_yourdfpy(name):
    """Independent parse of the same URDF (yourdfpy): every link's pose agrees at random q,
    including continuous joints (kinova) and locked fingers (panda)."""
    robot = load_robot(name)
    tree = kinematic_tree(robot)
    rng = np.random.default_rng(3)
    links = [ln for ln in tree.link_map if robot.model.existFrame(ln)]
    assert len(links) >= robot.n
    for _ in range(5):
        q, _, _ = robot.random_state(rng)
        cfg = dict(zip(robot.joint_names, q, strict=True))
        cfg.update(robot.locked_joints)
        tree.update_cfg({j: cfg.get(j, 0.0) for j in tree.actuated_joint_names})
        for ln in links:
            T_y = tree.get_transform(ln, tree.base_link)
            np.testing.assert_allclose(
                _pin_link_pose(robot, ln, q), T_y, atol=1e-9, err_msg=f"{name}: link {ln}"
            )


def test_home_posture_from_the_srdf_and_sines_around_it():
    """Panda's SRDF "default" posture (joints 1 and 3 not aligned, as they are at mid-range);
    the generic reference oscillates around it and stays inside the limits."""
    from thesis_ctl.trajectories import make_reference

    panda = load_robot("panda")
    np.testing.assert_allclose(panda.q_home, [0, -0.785, 0, -2.356, 0, 1.571, 0.785], atol=1e-3)
    ref = make_reference(
        "sines", panda.n, lower=panda.lower, upper=panda.upper, centre=panda.q_home
    )
    r, _, _ = ref.evaluate(np.linspace(0, 20, 2001))
    assert np.all(r > panda.lower) and np.all(r < panda.upper)
    np.testing.assert_allclose(r.mean(axis=0), panda.q_home, atol=0.2)
    kinova = load_robot("kinova")  # SRDF values outside the URDF's range come back by 2π
    assert np.all(kinova.q_home > np.where(np.isfinite(kinova.lower), kinova.lower, -np.pi))
    assert np.all(kinova.q_home < np.where(np.isfinite(kinova.upper), kinova.upper, np.pi))


# ------------------------------------------------------------------ locking and grippers
def test_parse_lock_joints():
    from thesis_ctl.errors import ConfigError
    from thesis_ctl.loading import parse_lock_joints

    assert parse_lock_joints("jointGripper") == {"jointGripper": None}
    assert parse_lock_joints(" j1=0.5 , j2,j3=-1e-1 ") == {"j1": 0.5, "j2": None, "j3": -0.1}
    assert parse_lock_joints("") == {}
    for bad, match in (
        ("j1=abc", "not a number"),
        ("=1", "no joint name"),
        ("j1,j1=2", "named twice"),
        ("j1=nan", "not finite"),
    ):
        with pytest.raises(ConfigError, match=match):
            parse_lock_joints(bad)


def test_lock_joints_at_a_value_matches_pinocchios_reduced_model(tmp_path, rng):
    """Locking j1 at 0.7 (mapping form) gives the dynamics of Pinocchio's own reduced model."""
    path = _write(tmp_path, ARM.format(transmission=""))
    r = load_robot(path, lock_joints={"j2": 0.7})
    assert r.n == 1 and r.locked_joints == {"j2": 0.7}
    full = load_robot(path)
    ref = pin.buildReducedModel(full.model, [full.model.getJointId("j2")], np.array([0.0, 0.7]))
    for _ in range(5):
        q, v, a = rng.standard_normal(1), rng.standard_normal(1), rng.standard_normal(1)
        np.testing.assert_allclose(
            r.rnea(q, v, a), pin.rnea(ref, ref.createData(), q, v, a), atol=1e-12
        )
    assert load_robot(path, lock_joints=["j2"]).locked_joints == {"j2": 0.0}
    assert load_robot(path, lock_joints={"j2": None}).locked_joints == {"j2": 0.0}
    with pytest.raises(ModelError, match="outside the joint's limits"):
        load_robot(path, lock_joints={"j2": 3.0})
    with pytest.raises(ModelError, match="a list of names or a mapping"):
        load_robot(path, lock_joints="j2")


@pytest.mark.parametrize(
    ("name", "gripper", "n_arm"),
    [
        ("panda", {"panda_finger_joint1", "panda_finger_joint2"}, 7),
        ("z1", {"jointGripper"}, 6),
        ("so100", {"gripper"}, 5),
        ("talos_arm", {"gripper_left_joint"}, 6),
    ],
)
def test_gripper_joints_of_example_robot_data_arms_are_locked_by_default(name, gripper, n_arm):
    """One rule: the joints that open and close the gripper are locked (and listed)."""
    r = load_robot(name)
    assert set(r.locked_joints) == gripper and r.n == n_arm
    assert not gripper & set(r.joint_names)
    assert all(jn in r.describe() for jn in gripper)


def test_default_locks_follow_the_rule_on_every_fixed_base_arm():
    """Every finger/gripper joint of a loadable fixed-base example-robot-data arm is locked by
    default, except wrist joints named after the gripper (``*GripperYaw``) and finger_edu, whose
    joints are the robot."""
    import re

    from thesis_ctl.loading import DEFAULT_LOCKS, example_robot_data_names, resolve_source

    finger = re.compile(r"finger|gripper", re.IGNORECASE)
    checked = 0
    for name in example_robot_data_names():
        try:
            src = resolve_source(name)
        except ModelError:
            continue  # floating base or no URDF
        if name == "finger_edu":
            continue
        from lxml import etree

        root = etree.fromstring(src.path.read_bytes())
        movable = [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]
        expected = {j for j in movable if finger.search(j) and not j.endswith("GripperYaw")}
        assert expected == set(DEFAULT_LOCKS.get(name, ())), name
        checked += 1
    assert checked >= 20


def test_z1_keeps_its_gripper_when_asked():
    r = load_robot("z1", lock_joints=())
    assert r.n == 7 and r.joint_names[-1] == "jointGripper" and r.locked_joints == {}


@pytest.mark.parametrize(("name", "n"), [("baxter", 15), ("bravo7_gripper", 6), ("tiago_pro", 21)])
def test_arms_refused_for_their_fingers_load_with_the_default_gripper_locks(name, n):
    """Mimic (baxter, tiago_pro) or massless (bravo7_gripper) fingers: refused unlocked, loaded
    with the default locks, and the refusal says what to lock."""
    r = load_robot(name)
    assert r.n == n and r.locked_joints
    with pytest.raises(ModelError, match="lock"):
        load_robot(name, lock_joints=())


# ------------------------------------------------------------------ names, empty arms, limits
def _corpus(*edits):
    from tests.urdf_corpus import ARM as CORPUS_ARM
    from tests.urdf_corpus import edit

    text = CORPUS_ARM
    for old, new in edits:
        text = edit(old, new, text)
    return text


def _reduced_reference(text, locked):
    """Pinocchio's own reduced model of ``text`` (locked joints at 0) — the independent side —
    with the corpus arm's armature on joint1 (drake rotor inertia 1e-4 · gear 100²)."""
    full = pin.buildModelFromXML(text)
    ids = [full.getJointId(jn) for jn in locked]
    ref = pin.buildReducedModel(full, ids, pin.neutral(full))
    if ref.existJointName("joint1"):
        armature = np.zeros(ref.nv)
        armature[ref.joints[ref.getJointId("joint1")].idx_v] = 1e-4 * 100**2
        ref.armature = armature
    return ref


def _assert_same_dynamics(robot, ref, rng):
    for _ in range(5):
        q, v, a = (rng.standard_normal(robot.n) * 0.5 for _ in range(3))
        np.testing.assert_allclose(
            robot.rnea(q, v, a), pin.rnea(ref, ref.createData(), q, v, a), atol=1e-12
        )


_MASSLESS_LINK3 = (
    """<link name="link3">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>""",
    '<link name="link3"/>',
)


def test_following_the_lock_hint_works_when_a_fixed_joint_shares_a_link_name(tmp_path, rng):
    """Kinova's Gen3 lite: the last joint moves a massless link END_EFFECTOR, and a fixed joint
    is named END_EFFECTOR too (URDF allows it). The refusal's hint (lock the joint) must load,
    with the dynamics of the same arm whose fixed joint has another name."""
    clash = ('<joint name="tool_joint" type="fixed">', '<joint name="link3" type="fixed">')
    path = _write(tmp_path, _corpus(_MASSLESS_LINK3, clash))
    with pytest.raises(ModelError, match=r"massless moving body.*lock_joints=\['joint3'\]"):
        load_robot(path)
    r = load_robot(path, lock_joints=["joint3"])
    assert r.n == 2 and r.joint_names == ["joint1", "joint2"]
    assert r.locked_joints == {"joint3": 0.0}
    ref = _reduced_reference(_corpus(_MASSLESS_LINK3), ["joint3"])
    _assert_same_dynamics(r, ref, rng)
    # the shared name means the link; the fixed joint's frame is renamed, not lost
    assert r.model.frames[r.frame_id("link3")].type == pin.FrameType.BODY
    assert r.model.existFrame("link3__fixed", pin.FrameType.FIXED_JOINT)
    # and the arm runs: computed torque tracks a sines reference
    from thesis_ctl import simulate
    from thesis_ctl.controllers import make
    from thesis_ctl.experiments import reference_for
    from thesis_ctl.metrics import thesis_metrics

    # the ideal plant and a law without the friction feedforward: the corpus arm's <dynamics
    # damping friction> is ignored on both sides (thesis_ctl.plant, Controller)
    res = simulate(
        r,
        make("computed_torque", r.copy(), friction_compensation="off"),
        reference_for(r),
        duration=0.2,
        dt=1e-3,
        friction=False,
    )
    assert not res.diverged
    assert max(thesis_metrics(res)["tracking_error_pct"]) < 1e-6


def test_a_movable_joint_sharing_a_link_name_keeps_its_name(tmp_path, rng):
    """A movable joint named like a link (here joint2 → "link1"): any lock used to fail in
    buildReducedModel ("Several frames match"); it keeps its name, the link keeps the frame."""
    text = _corpus(
        ('<joint name="joint2" type="revolute">', '<joint name="link1" type="revolute">')
    )
    path = _write(tmp_path, text)
    for locks in ((), ("joint3",), ("link1",)):
        r = load_robot(path, lock_joints=locks)
        expected = [jn for jn in ("joint1", "link1", "joint3") if jn not in locks]
        assert r.joint_names == expected
        assert r.model.frames[r.frame_id("link1")].type == pin.FrameType.BODY
        ref = _reduced_reference(_corpus(), [{"link1": "joint2"}.get(j, j) for j in locks])
        _assert_same_dynamics(r, ref, rng)
    r = load_robot(path, lock_joints=["joint3"])
    joint_frame = r.model.getFrameId("link1", pin.FrameType.JOINT)
    assert r.model.frames[joint_frame].parentJoint == r.model.getJointId("link1") == 2


def test_no_movable_joint_is_refused_at_load_time(tmp_path):
    """n = 0 used to load and fail later with an unrelated TrajectoryError."""
    one_link = '<?xml version="1.0"?>\n<robot name="r"><link name="base"/></robot>\n'
    path = _write(tmp_path, one_link, "nojoint.urdf")
    with pytest.raises(ModelError, match=r"nojoint\.urdf.*no movable joint: it has no <joint>"):
        load_robot(path)
    fixed_only = _corpus(
        *(
            (f'<joint name="joint{i}" type="{t}">', f'<joint name="joint{i}" type="fixed">')
            for i, t in ((1, "revolute"), (2, "revolute"), (3, "prismatic"))
        )
    )
    with pytest.raises(ModelError, match=r"no movable joint: its 4 joint\(s\) are all fixed"):
        load_robot(_write(tmp_path, fixed_only, "fixed.urdf"))
    path = _write(tmp_path, _corpus())
    with pytest.raises(ModelError, match=r"arm\.urdf.*no movable joint after locking"):
        load_robot(path, lock_joints=["joint1", "joint2", "joint3"])
    assert load_robot(path, lock_joints=["joint1", "joint2"]).n == 1


def test_zero_effort_and_velocity_mean_no_limit_given(tmp_path):
    """URDF effort="0" (the KUKA ROS-Industrial files) is "not given", not "saturate at 0":
    inf in Robot.effort_limit and in the model itself; a given limit is kept."""
    text = _corpus(
        ('effort="40" velocity="2.0"', 'effort="0" velocity="2.0"'),
        ('effort="20" velocity="2.0"', 'effort="20" velocity="0"'),
    )
    r = load_robot(_write(tmp_path, text))
    np.testing.assert_array_equal(r.effort_limit, [np.inf, 20.0, 100.0])
    np.testing.assert_array_equal(r.velocity_limit, [2.0, np.inf, 0.5])
    np.testing.assert_array_equal(r.model.effortLimit, r.effort_limit)
    np.testing.assert_array_equal(r.model.velocityLimit, r.velocity_limit)
    assert np.array_equal(r.copy().effort_limit, r.effort_limit)
