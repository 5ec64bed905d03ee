"""A MuJoCo model of a hexdyn robot, built from the same URDF, and the state conversions.

MuJoCo is a second, independent rigid-body engine: the tests check hexdyn's joint torques
against its inverse dynamics, and :func:`hexdyn.simulate` lets it integrate the robot driven by
the planned torques. The model is built with :class:`mujoco.MjSpec` from the URDF text:

* every ``<visual>`` and every mesh collision is removed (meshes behind ``package://`` do not
  load, and only the feet touch the floor);
* ``compiler.inertiafromgeom`` is off (a link without ``<inertial>`` is massless, as in
  Pinocchio, instead of getting its collision geometry's mass) and ``fusestatic`` is off (every
  link, the feet among them, stays a body of its own);
* a free joint is added to the root link (the trunk);
* a payload (:class:`hexdyn.payload.Payload`) is added to the trunk body's mass and inertia,
  at its centre in the trunk frame, as :func:`hexdyn.payload.with_payload` adds it to
  Pinocchio's model.

Conventions differ from Pinocchio's:

======================  ==================================  ===========================
quantity                Pinocchio (hexdyn)                  MuJoCo
======================  ==================================  ===========================
base orientation        ``qx qy qz qw``                     ``qw qx qy qz``
base linear velocity    base frame                          world frame
base angular velocity   base frame                          base frame
base linear accel.      ``d/dt`` of the base-frame velocity ``d/dt`` of the world one
base generalized force  base frame (force, moment)          world force, base-frame moment
======================  ==================================  ===========================
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError
from hexdyn.model.foot_inference import add_foot_links
from hexdyn.model.robot import Robot
from hexdyn.payload import Payload
from hexdyn.rotations import quaternion_matrices, wxyz_from_xyzw, xyzw_from_wxyz

#: Effort limits at least this large (N·m or N) are read as "no limit" (URDFs write 1000).
UNBOUNDED_EFFORT = 999.0


@dataclass(frozen=True)
class MujocoRobot:
    """A compiled MuJoCo model of a hexdyn robot and the index maps between the two.

    Attributes:
        model: the ``mujoco.MjModel``.
        qpos_joints: (n_joints,) qpos address of each of hexdyn's joints, in
            ``robot.joint_names`` order.
        dof_joints: (n_joints,) dof address of each joint, same order.
        foot_bodies: (n_legs,) MuJoCo body id of each leg's foot frame, leg order.
        trunk_body: body id of the trunk (the free joint's body).
        notes: what was changed to make MuJoCo accept the robot, one line each.
    """

    model: Any
    qpos_joints: np.ndarray
    dof_joints: np.ndarray
    foot_bodies: np.ndarray
    trunk_body: int
    notes: tuple[str, ...] = ()


def mujoco_urdf_text(robot: Robot) -> tuple[str, tuple[str, ...]]:
    """The robot's URDF without visuals and mesh collisions, ready for MuJoCo's parser.

    Args:
        robot: the robot (its ``urdf_path`` is read again).

    Returns:
        The URDF text and the names of the links without ``<inertial>``.

    Raises:
        ModelError: the file is not well-formed XML.
    """
    try:
        root = ET.fromstring(robot.urdf_path.read_text(encoding="utf-8"))
    except ET.ParseError as exc:
        raise ModelError(f"{robot.urdf_path} is not well-formed XML: {exc}") from exc
    massless = tuple(
        link.attrib.get("name", "")
        for link in root.findall("link")
        if link.find("inertial") is None
    )
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            if collision.find("geometry/mesh") is not None:
                link.remove(collision)
    for joint in root.findall("joint"):
        # URDF damping and friction are not part of hexdyn's rigid-body model
        for dynamics in joint.findall("dynamics"):
            joint.remove(dynamics)
    add_foot_links(root, robot)  # the feet hexdyn inferred from the geometry, as links
    return ET.tostring(root, encoding="unicode"), massless


def _refusal(message: str) -> str:
    """Hexdyn's wording of MuJoCo's compile error: the element and the property."""
    element = re.search(r"Element name '([^']*)'", message)
    link = element.group(1) if element else "(unnamed)"
    first = message.strip().splitlines()[0].removeprefix("Error: ").strip()
    if "inertia" in first or "mass" in first:
        repair = (
            ", or pass balance_inertia=True to let MuJoCo raise the smallest principal moment"
            if "triangle" in first or "A + B" in first
            else ""
        )
        return (
            f"MuJoCo refuses the inertia of link {link!r}: {first} (Pinocchio accepts it); "
            f"fix the link's <inertial> in the URDF{repair}"
        )
    return f"MuJoCo cannot compile the robot at link {link!r}: {first}"


def build_mujoco_robot(
    robot: Robot,
    *,
    balance_inertia: bool = False,
    spec_hook: Any = None,
    payload: Payload | None = None,
) -> MujocoRobot:
    """Compile a MuJoCo model of the robot with a free joint at the trunk.

    Args:
        robot: a floating-base robot.
        balance_inertia: let MuJoCo repair inertias that break the triangle inequality
            (``compiler.balanceinertia``); off by default, and reported in ``notes`` when on.
        spec_hook: called with the ``mujoco.MjSpec`` and the foot body names before compiling,
            to add a floor, actuators or contact geometry.
        payload: a payload carried by the trunk (:func:`add_payload`); None or empty: none.
            ``robot`` is the robot without it (its URDF is read again).

    Returns:
        The :class:`MujocoRobot`.

    Raises:
        ModelError: the robot has no floating base, or MuJoCo refuses it (naming the link and
            the property).
    """
    import mujoco

    if not robot.floating_base:
        raise ModelError("a MuJoCo model needs a floating-base robot; load it with floating_base")
    text, _ = mujoco_urdf_text(robot)
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot read {robot.urdf_path}: {exc}") from exc
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.compiler.balanceinertia = bool(balance_inertia)
    spec.option.gravity = np.asarray(robot.gravity_world, dtype=float)
    trunk = spec.body(robot.trunk_frame)
    if trunk is None:
        raise ModelError(f"MuJoCo's import of {robot.urdf_path} has no body {robot.trunk_frame!r}")
    trunk.add_freejoint()
    if payload is not None and not payload.empty:
        add_payload(trunk, payload)
    feet = [leg.foot_frame for leg in robot.legs]
    if callable(spec_hook):
        spec_hook(spec, feet)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(_refusal(str(exc))) from exc
    notes: tuple[str, ...] = ()
    if balance_inertia:
        notes = ("MuJoCo's balanceinertia adjusted inertias that break the triangle inequality",)

    def ident(kind: mujoco.mjtObj, name: str) -> int:
        index = mujoco.mj_name2id(model, kind, name)
        if index < 0:
            raise ModelError(f"MuJoCo's model of {robot.urdf_path} has no {name!r}")
        return int(index)

    joints = [ident(mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.joint_names]
    return MujocoRobot(
        model=model,
        qpos_joints=np.array([model.jnt_qposadr[j] for j in joints], dtype=int),
        dof_joints=np.array([model.jnt_dofadr[j] for j in joints], dtype=int),
        foot_bodies=np.array([ident(mujoco.mjtObj.mjOBJ_BODY, f) for f in feet], dtype=int),
        trunk_body=ident(mujoco.mjtObj.mjOBJ_BODY, robot.trunk_frame),
        notes=notes,
    )


def _body_inertia(body: Any) -> np.ndarray:
    """(3, 3) a spec body's rotational inertia about its centre ``ipos``, body axes, kg m^2."""
    full = np.asarray(body.fullinertia, dtype=float)
    if np.isfinite(full).all() and body.explicitinertial and np.any(full != 0.0):
        xx, yy, zz, xy, xz, yz = full
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    quat = xyzw_from_wxyz(body.iquat)
    rotation = quaternion_matrices(quat / np.linalg.norm(quat))
    return rotation @ np.diag(np.asarray(body.inertia, dtype=float)) @ rotation.T


def add_payload(body: Any, payload: Payload) -> None:
    """Add a payload to a ``mujoco.MjSpec`` body's mass, centre and inertia (its own frame).

    The payload (mass ``m_p`` at ``c_p``, inertia ``I_p`` about ``c_p``, the body's axes; a
    point mass without ``I_p``) and the body's own inertial (``m``, ``c``, ``I``) become one by
    Pinocchio's ``Inertia`` addition (the parallel-axis theorem), as
    :func:`hexdyn.payload.with_payload` adds them to the Pinocchio model.
    """
    own = pin.Inertia(float(body.mass), np.asarray(body.ipos, dtype=float), _body_inertia(body))
    added = pin.Inertia(
        payload.mass_kg, np.asarray(payload.com_body_m, dtype=float), payload.inertia_matrix
    )
    both = own + added
    total, combined, inertia = float(both.mass), np.array(both.lever), np.array(both.inertia)
    body.mass = total
    body.ipos = combined
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = [0.0, 0.0, 0.0]
    body.fullinertia = [
        inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]
    ]
    body.explicitinertial = True


def to_mujoco_state(
    mj: MujocoRobot, robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """MuJoCo's qpos, qvel (and qacc) of one Pinocchio state.

    Args:
        mj: the MuJoCo model.
        robot: the robot.
        q: (nq,) ``[x y z qx qy qz qw joints]``.
        v: (nv,) ``[linear, angular (base frame), joints]``.
        a: (nv,) the time derivative of v, or None.

    Returns:
        ``(qpos, qvel, qacc)``; qacc is None when ``a`` is.
    """
    model = mj.model
    quat = np.asarray(q[3:7], dtype=float)
    rotation = quaternion_matrices(quat / np.linalg.norm(quat))
    qpos = np.zeros(model.nq)
    qpos[:3] = q[:3]
    qpos[3:7] = wxyz_from_xyzw(quat)
    qpos[mj.qpos_joints] = q[robot.idx_q_joints]
    linear_body, angular_body = v[:3], v[3:6]
    qvel = np.zeros(model.nv)
    qvel[:3] = rotation @ linear_body
    qvel[3:6] = angular_body
    qvel[mj.dof_joints] = v[robot.idx_v_joints]
    if a is None:
        return qpos, qvel, None
    qacc = np.zeros(model.nv)
    # d/dt (R v_b) = R (a_b + w_b x v_b)
    qacc[:3] = rotation @ (a[:3] + np.cross(angular_body, linear_body))
    qacc[3:6] = a[3:6]
    qacc[mj.dof_joints] = a[robot.idx_v_joints]
    return qpos, qvel, qacc


def from_mujoco_configuration(mj: MujocoRobot, robot: Robot, qpos: np.ndarray) -> np.ndarray:
    """Pinocchio's q ``[x y z qx qy qz qw joints]`` of MuJoCo's qpos.

    Args:
        mj: the MuJoCo model.
        robot: the robot.
        qpos: (model.nq,) or (N, model.nq) MuJoCo configurations.

    Returns:
        (nq,) or (N, nq), the same leading shape.
    """
    qpos = np.asarray(qpos, dtype=float)
    q = np.zeros((*qpos.shape[:-1], robot.model.nq))
    q[..., :3] = qpos[..., :3]
    q[..., 3:7] = xyzw_from_wxyz(qpos[..., 3:7])
    q[..., robot.idx_q_joints] = qpos[..., mj.qpos_joints]
    return q


def effort_limits(robot: Robot) -> np.ndarray:
    """(n_joints,) the URDF's effort limits, N·m; inf where none or absurd (>= 999)."""
    limits = np.asarray(robot.model.effortLimit, dtype=float)[robot.idx_v_joints].copy()
    limits[~np.isfinite(limits) | (limits <= 0.0) | (limits >= UNBOUNDED_EFFORT)] = np.inf
    return limits
