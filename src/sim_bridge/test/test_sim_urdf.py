"""The URDF converter (sim_bridge.urdf) on any model of bodies and hinge or slide joints (issue 23).

Oracle: the forward kinematics of a URDF parser (yourdfpy) at a random joint configuration put
every body's link where MuJoCo puts the body (xpos, xquat; moved to its joint's anchor), on this robot and on a branched,
humanoid-like model with several joints per body about offset anchors; the /tf transforms
chained from the root do the same, with a free joint too.
"""

from __future__ import annotations

import io

import mujoco
import numpy as np
import pytest

from lab_core.worlds import get_world
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation
from sim_bridge.urdf import urdf_from_model

yourdfpy = pytest.importorskip("yourdfpy")

BRANCHED = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1"/>
    <body name="torso" pos="0 0 1.2" quat="0.9659 0 0.2588 0">
      <joint name="slide_z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0" pos="0.05 0 -0.1"/>
      <geom type="capsule" size="0.1 0.2" rgba="0.2 0.4 0.8 1"/>
      <body name="head" pos="0 0 0.4"><geom type="sphere" size="0.1"/></body>
      <body name="left_thigh" pos="0 0.1 -0.3" euler="10 0 5">
        <joint name="left_hip_y" axis="0 1 0" range="-1 1" pos="0 0 0.05"/>
        <joint name="left_hip_x" axis="1 0 0" range="-0.5 0.5" pos="0.01 0 0.05"/>
        <geom type="cylinder" size="0.05 0.2" pos="0 0 -0.2" contype="1"/>
        <body name="left_shin" pos="0 0 -0.45">
          <joint name="left_knee" axis="0 1 0" range="-2 0" pos="0 0 0.02"/>
          <geom type="box" size="0.04 0.04 0.2" pos="0 0 -0.2"/>
          <geom type="ellipsoid" size="0.05 0.08 0.02" pos="0.05 0 -0.42"/>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.1 -0.3">
        <joint name="right_hip_y" axis="0 1 0"/>
        <geom type="cylinder" size="0.05 0.2" pos="0 0 -0.2"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _random_pose(model: mujoco.MjModel, seed: int) -> mujoco.MjData:
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            data.qpos[adr:adr + 3] = rng.uniform(-1, 1, 3)
            q = rng.normal(size=4)
            data.qpos[adr + 3:adr + 7] = q / np.linalg.norm(q)
        else:
            lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-1.0, 1.0)
            data.qpos[adr] = rng.uniform(lo, hi)
    mujoco.mj_kinematics(model, data)
    return data


def _pose_matrix(xpos, xquat, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The frame ``offset`` (in the frame) of the frame at ``xpos``, ``xquat``, as a 4 x 4 matrix."""
    m = np.eye(4)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(xquat, float))
    m[:3, :3] = mat.reshape(3, 3)
    m[:3, 3] = np.asarray(xpos) + m[:3, :3] @ np.asarray(offset)
    return m


def _parsed(urdf) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(io.StringIO(urdf.xml), load_meshes=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)


def _check_fk(model, urdf, seed):
    data = _random_pose(model, seed)
    robot = _parsed(urdf)
    cfg = {j.name: data.qpos[j.qpos_adr] - j.qpos0[0] for j in urdf.joints if j.kind not in ("fixed", "floating")}
    robot.update_cfg(cfg)
    for body in range(1, model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        got = robot.get_transform(name, urdf.root)
        want = _pose_matrix(data.xpos[body], data.xquat[body], urdf.frame_offsets[name])
        np.testing.assert_allclose(got, want, atol=1e-9, err_msg=name)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_parser_puts_every_link_where_mujoco_puts_its_body_on_a_branched_model(seed):
    model = mujoco.MjModel.from_xml_string(BRANCHED)
    urdf = urdf_from_model(model, "biped")
    _check_fk(model, urdf, seed)
    robot = _parsed(urdf)
    knee = robot.joint_map["left_knee"]
    assert knee.type == "revolute" and (knee.limit.lower, knee.limit.upper) == pytest.approx((np.radians(-2), 0))
    assert robot.joint_map["right_hip_y"].type == "continuous" and robot.joint_map["slide_z"].type == "prismatic"
    assert robot.link_map["left_shin"].inertial.mass == pytest.approx(model.body_mass[model.body("left_shin").id])
    assert len(robot.link_map["left_shin"].visuals) == 2 and robot.link_map["left_thigh"].collisions


def test_the_robot_converts_with_its_seven_limited_joints_and_the_links_follow_the_sim():
    sim = Simulation(get_world("flat"), RobotSpec())
    for _ in range(150):
        sim.step(np.full(7, 0.3))
    model = mujoco.MjModel.from_xml_string(sim.description_mjcf)
    urdf = urdf_from_model(model, "amphibot", root_link="arena")
    robot = _parsed(urdf)
    for i in range(1, 8):
        joint = robot.joint_map[f"joint_{i}"]
        assert joint.type == "revolute" and joint.axis.tolist() == [0.0, 0.0, 1.0]
        assert (joint.limit.lower, joint.limit.upper) == pytest.approx((-np.pi / 2, np.pi / 2))
    assert {"head", "element_1", "element_7"} <= set(robot.link_map)
    _check_fk(model, urdf, 3)
    # every body moves on /tf: each hangs on its own joint (the root on the last of its three)
    assert {child for _, child, _, _ in urdf.transforms(model.qpos0)} >= {f"element_{i}" for i in range(1, 8)} | {"head"}


def _chained(urdf, qpos) -> dict[str, np.ndarray]:
    """Every link's pose in the root by chaining the /tf and /tf_static transforms."""
    edges = {child: (parent, _pose_matrix(xyz, q)) for parent, child, xyz, q in
             [*urdf.transforms(qpos), *urdf.static_transforms()]}
    poses = {urdf.root: np.eye(4)}

    def pose(link: str) -> np.ndarray:
        if link not in poses:
            parent, m = edges[link]
            poses[link] = pose(parent) @ m
        return poses[link]

    return {link: pose(link) for link in urdf.links}


@pytest.mark.parametrize("free", [False, True])
def test_the_tf_transforms_chain_to_every_bodys_pose(free):
    xml = BRANCHED.replace('<joint name="slide_z" type="slide" axis="0 0 1"/>\n      '
                           '<joint name="pitch" type="hinge" axis="0 1 0" pos="0.05 0 -0.1"/>',
                           '<freejoint name="root"/>') if free else BRANCHED
    model = mujoco.MjModel.from_xml_string(xml)
    urdf = urdf_from_model(model, "biped")
    assert any(j.kind == "floating" for j in urdf.joints) == free
    data = _random_pose(model, 7)
    poses = _chained(urdf, data.qpos)
    for body in range(1, model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        want = _pose_matrix(data.xpos[body], data.xquat[body], urdf.frame_offsets[name])
        np.testing.assert_allclose(poses[name], want, atol=1e-9, err_msg=name)


def test_a_ball_joint_is_refused_naming_it():
    model = mujoco.MjModel.from_xml_string(BRANCHED.replace('<joint name="right_hip_y" axis="0 1 0"/>',
                                                            '<joint name="right_hip" type="ball"/>'))
    with pytest.raises(ValueError, match="joint 'right_hip' is a ball joint"):
        urdf_from_model(model, "biped")
