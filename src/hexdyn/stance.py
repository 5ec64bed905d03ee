"""The nominal stance and a walking plan each robot's legs can reach.

Nominal stance: where each foot stands, in the body frame, at the middle of its stroke. For the
paper's hexapod it is the paper's: each foot 0.193 m out from its hip (leg frame y) on the
ground, below the hip. With ``GaitPlan.foot_reach_m = None`` it comes from the robot: the leg
map's nominal feet (``joints_rad`` or ``foot_body_m``) where it gives them, else the feet where
Pinocchio's neutral configuration puts them; either way lowered onto the ground plane
``z = -body_height_m`` of the body frame.

:func:`default_plan` chooses the walking options for a robot: the paper's :class:`GaitPlan` for
the paper's hexapod, and for any other robot a body height, stroke, step height and cycle time
its legs can reach (checked by inverse kinematics), unless its leg map's ``[stance]`` sets them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from hexdyn._checks import require_robot
from hexdyn.errors import ModelError, ParameterError
from hexdyn.model.robot import Robot
from hexdyn.plan import GaitPlan
from hexdyn.trajectory import SwingParams
from hexdyn.trajectory._legs import leg_axes

if TYPE_CHECKING:  # pragma: no cover
    from hexdyn.kinematics import LegKinematics

#: Body height of a default plan as a fraction of the height at which the legs are stretched.
HEIGHT_FRACTION = 0.8
#: Stroke and step height of a default plan, as fractions of the hip's height above the ground.
STROKE_FRACTION = 0.4
STEP_FRACTION = 0.15
#: The smallest sigma_min / sigma_max of the foot Jacobian a default plan accepts.
MIN_CONDITIONING = 0.05
#: A neutral-pose foot this deep below its hip per unit of its horizontal distance is a stance.
NEUTRAL_STANCE_SLOPE = 0.5
#: Points per axis of the grid a workspace stance is chosen from.
WORKSPACE_GRID = 20
#: A workspace stance is at least this fraction of the leg's deepest reach below its hip.
WORKSPACE_DEPTH_FRACTION = 0.5
#: The room a workspace stance keeps for the stroke and the step, as a fraction of the reach.
WORKSPACE_ROOM = 0.15
#: The motion planner maps foot velocities through a square foot Jacobian: 3 joints per leg.
PLANNER_JOINTS_PER_LEG = 3


def hips_below_ground(robot: Robot, height_m: float, name: str = "body_height_m") -> str | None:
    """Why a body height puts a hip at or below the ground, or None where every hip is above it.

    ``height_m`` is the root link's origin above the ground (``GaitPlan.body_height_m``); the
    lowest hip stands ``height_m + min(hip z)`` above it, the hips' z in the root frame. A
    root below the hips (a ``base_footprint``) has a body height <= 0 and its hips above the
    ground: that is fine.

    Args:
        robot: the robot.
        height_m: the root's height above the ground, m.
        name: the setting that gave ``height_m``, for the message.

    Returns:
        A message naming ``name``, the lowest hip and its height, and the smallest height that
        puts it above the ground; None where the hips are above the ground.
    """
    hips_z = robot.hips_body_m[:, 2]
    i = int(np.argmin(hips_z))
    hip_height = float(height_m + hips_z[i])
    if hip_height > 0.0:
        return None
    leg = robot.legs[i]
    return (
        f"{name} = {height_m:g} m puts hip {leg.number} ({leg.name}) at {hip_height:.3f} m, not "
        f"above the ground; {name} is the height of the origin of the root link "
        f"{robot.trunk_frame!r}, {float(hips_z[i]):.3f} m below that hip, so set it above "
        f"{-float(hips_z[i]):.3f} m"
    )


def check_hips_above_ground(robot: Robot, plan: GaitPlan) -> None:
    """Raise ParameterError where the plan's body height (or end height) puts a hip below ground.

    Args:
        robot: the robot.
        plan: the walking options (``body_height_m``, ``body_height_end_m``).

    Raises:
        ParameterError: naming the setting, the lowest hip's height and the fix.
    """
    for name in ("body_height_m", "body_height_end_m"):
        value = getattr(plan, name)
        if value is None:
            continue
        problem = hips_below_ground(robot, float(value), name)
        if problem is not None:
            raise ParameterError(name, value, problem)


def trunk_centre_body(robot: Robot, plan: GaitPlan) -> np.ndarray | None:
    """The trunk's centre, body frame, m (3,): None where it is the root link's origin.

    The point mass of the paper's and the QP's models, the point the whole-body model
    balances moments about and the crawl's trunk sway's point mass.

    None (the root link's origin) where that origin is at the trunk, and the hips' centroid
    where the root's origin lies nearer the ground than to the hips (``body_height_m`` below
    the hips' centroid's height above the origin: a ``base_footprint``, a trunk link whose
    origin is at the feet's level). The balance is the same; the regularized least squares
    weighs the moments' residual about that point, so that where the root link's origin is
    does not change the forces.

    Args:
        robot: the robot.
        plan: the walking options.

    Returns:
        The centre, or None for the root's origin.
    """
    centre = robot.hip_centre_body_m
    if plan.body_height_m >= float(centre[2]):
        return None
    return np.array(centre, dtype=float)


def _gravity(robot: Robot) -> float:
    """The magnitude of the robot's gravity, m/s^2 (9.81 when it has none set)."""
    g = float(np.linalg.norm(robot.gravity_world))
    return g if g > 0 else 9.81


def neutral_feet_body(robot: Robot) -> np.ndarray:
    """Foot positions at the neutral configuration, body frame, m, (n_legs, 3).

    A copy of :attr:`Robot.neutral_feet_body_m <hexdyn.model.robot.Robot.neutral_feet_body_m>`.
    """
    return robot.neutral_feet_body_m.copy()


def stance_feet_body(robot: Robot) -> np.ndarray:
    """The robot's own stance, body frame, m, (n_legs, 3), not lowered to the ground.

    Per leg: the leg map's nominal foot where it gives one; else the neutral pose's foot where
    that pose is a stance (:func:`neutral_is_stance`); else the leg's workspace stance
    (:func:`workspace_feet_body`). Kept with the robot.
    """
    return robot.derived("stance_feet_body", lambda: _stance_feet_body(robot)).copy()


def _stance_feet_body(robot: Robot) -> np.ndarray:
    feet = neutral_feet_body(robot)
    own = neutral_is_stance(robot)
    if not np.all(own):
        workspace = workspace_feet_body(robot)
        feet[~own] = workspace[~own]
    for i, leg in enumerate(robot.legs):
        if leg.nominal_foot_body is not None:
            feet[i] = leg.nominal_foot_body
    return feet


def neutral_is_stance(robot: Robot) -> np.ndarray:
    """(n_legs,) whether each leg's neutral-pose foot is a stance: well below its hip.

    A foot is a stance when its depth below the hip is at least :data:`NEUTRAL_STANCE_SLOPE`
    times its horizontal distance from the hip (legs hanging down, or bent down at the knee);
    a leg stretched out sideways (the zero pose of most hobby hexapods) is not.
    """
    feet = neutral_feet_body(robot)
    hips = np.array([leg.hip_position_body for leg in robot.legs], dtype=float)
    depth = hips[:, 2] - feet[:, 2]
    across = np.linalg.norm((feet - hips)[:, :2], axis=-1)
    return np.asarray(depth > 0.0) & (depth >= NEUTRAL_STANCE_SLOPE * across)


def _outward(robot: Robot, i: int) -> np.ndarray:
    """Leg i's horizontal outward direction, body frame, (3,).

    From the hip to its neutral foot, else from the trunk's centre to the hip, else the side.
    """
    leg = robot.legs[i]
    hip = np.asarray(leg.hip_position_body, dtype=float)
    for vector in (neutral_feet_body(robot)[i] - hip, hip):
        flat = np.array([vector[0], vector[1], 0.0])
        if np.linalg.norm(flat) > 1e-3:
            return flat / np.linalg.norm(flat)
    return np.array([0.0, -1.0 if leg.side == "right" else 1.0, 0.0])


def workspace_feet_body(robot: Robot) -> np.ndarray:
    """Each leg's workspace stance, body frame, m, (n_legs, 3).

    In the vertical plane through the hip along the leg's outward direction (:func:`_outward`),
    a grid of foot points (out to the leg's reach, down to its reach below the hip) is solved
    by inverse kinematics within the joint limits. Each point is scored by the smallest
    foot-Jacobian conditioning (sigma_min / sigma_max) over itself and its room: the points
    :data:`WORKSPACE_ROOM` of the reach to either side across the leg (horizontally: the
    stroke's room) and above it (the step's), 0 if one of them is out of reach. The stance is
    the best-scored point (the knee bent, room in every direction) among those at least
    :data:`WORKSPACE_DEPTH_FRACTION` of the leg's deepest reachable point below the hip (the
    body carried high). Legs alike in their own frames (chain, limits, seed, grid) share one
    search.

    Raises:
        ModelError: a leg reaches no point below its hip (the message names the leg).
    """
    from hexdyn.kinematics import leg_kinematics

    kins = leg_kinematics(robot)
    out = np.empty((robot.n_legs, 3))
    unit = np.linspace(0.05, 1.0, WORKSPACE_GRID)
    radius, depth = (a.ravel() for a in np.meshgrid(unit, unit, indexing="ij"))
    room = WORKSPACE_ROOM * np.array(
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    )
    done: dict[bytes, np.ndarray] = {}  # legs alike in their own frames share the search
    for i, kin in enumerate(kins):
        reach = float(kin.reach_m)
        rotation = np.asarray(kin.hip_rotation_body, dtype=float)
        # the grid in the leg frame, its axes rounded so that legs alike share it exactly
        horizontal = _outward(robot, i)
        across = np.cross(np.array([0.0, 0.0, 1.0]), horizontal)
        outward, down, side = (
            np.round(rotation.T @ axis, 12) + 0.0
            for axis in (horizontal, np.array([0.0, 0.0, -1.0]), across)
        )
        points_leg = reach * (radius[:, None] * outward + depth[:, None] * down)
        shifts = reach * room @ np.array([side, np.zeros(3), -down])
        targets = (points_leg[:, None, :] + shifts[None, :, :]).reshape(-1, 3)
        points = kin.leg_to_body(points_leg)
        key = _alike_key(kin, targets)
        if key is not None and key in done:
            out[i] = kin.leg_to_body(done[key])
            continue
        ok = kin.reachable(targets).reshape(len(points), len(room))
        if not np.any(ok[:, 0]):
            leg = kin.leg
            raise ModelError(
                f"leg {leg.number} ({leg.name}) reaches no point below its hip within its joint "
                "limits; give its stance in a leg map (joints_rad or foot_body_m, "
                "docs/legmap.md)"
            )
        quality = np.zeros(ok.shape)
        q = kin.ik(targets[ok.ravel()])
        s = np.linalg.svd(kin.jacobian(q), compute_uv=False)
        quality[ok] = s[:, -1] / np.maximum(s[:, 0], 1e-300)
        score = quality.min(axis=1)
        deep = ok[:, 0] & (depth >= WORKSPACE_DEPTH_FRACTION * depth[ok[:, 0]].max())
        candidates = np.flatnonzero(deep)
        # the best-scored point; among equals, the deeper one
        best = candidates[np.lexsort((-depth[candidates], -np.round(score[candidates], 3)))[0]]
        out[i] = points[best]
        if key is not None:
            done[key] = points_leg[best]
    return out


def _alike_key(kin: LegKinematics, targets_leg: np.ndarray) -> bytes | None:
    """A key equal for legs whose IK of the same leg-frame targets gives the same answers.

    The chain, joint limits, seed and the targets themselves; None for a leg without a chain
    (a DH leg: the paper's legs never take the workspace stance).
    """
    from hexdyn.kinematics.numeric import NumericLeg

    if not isinstance(kin, NumericLeg):
        return None
    chain = kin.chain
    parts = (
        chain.placements,
        chain.axes,
        chain.foot,
        kin.lower_rad,
        kin.upper_rad,
        kin.nominal_rad,
        targets_leg,
    )
    return b"".join(np.asarray(a, dtype=float).tobytes() for a in parts)


def nominal_feet_body(robot: Robot, plan: GaitPlan) -> np.ndarray:
    """The middle of each foot's stroke, body frame, on the ground, m, (n_legs, 3).

    Args:
        robot: the robot.
        plan: the walking options (``foot_reach_m``, ``foot_x_m``, ``body_height_m``).
    """
    feet = np.empty((robot.n_legs, 3))
    if plan.foot_reach_m is not None:
        for i, leg in enumerate(robot.legs):
            side = -1.0 if leg.side == "right" else 1.0
            feet[i, 0] = leg.hip_position_body[0] + plan.foot_x_m
            feet[i, 1] = leg.hip_position_body[1] + side * plan.foot_reach_m
    else:
        own = stance_feet_body(robot)
        feet[:, :2] = own[:, :2]
        feet[:, 0] += plan.foot_x_m
    feet[:, 2] = -plan.body_height_m
    return feet


# --------------------------------------------------------------------------- reachability
def _conditioning(kin: LegKinematics, targets_leg: np.ndarray) -> float:
    """The smallest sigma_min / sigma_max of the foot Jacobian over targets (all reachable)."""
    q = kin.ik(targets_leg)
    s = np.linalg.svd(kin.jacobian(q), compute_uv=False)
    return float(np.min(s[..., -1] / s[..., 0]))


def plan_problems(
    robot: Robot,
    plan: GaitPlan,
    kinematics: tuple[LegKinematics, ...] | None = None,
    *,
    min_conditioning: float = 0.0,
) -> list[str]:
    """Why a plan's footholds and swing apexes are out of some leg's reach (empty if none).

    Checks, per leg, seven points along the support stroke (the nominal foot +- half the
    stroke along x, on the ground) and the swing's middle point (the nominal foot raised by the
    step height and pushed out by the lateral offset) by inverse kinematics within the joint
    limits, and optionally the foot Jacobian's conditioning there. The points are those of the
    straight walk: a trot's diagonal sway (``GaitPlan.sway``) moves the body sideways by up to
    half the stroke times the diagonal's slope, which :func:`~hexdyn.motion.plan_motion`'s
    inverse kinematics checks (every built-in quadruped's default plan reaches it).

    Args:
        robot: the robot.
        plan: the walking options.
        kinematics: per-leg kinematics (default ``leg_kinematics(robot)``).
        min_conditioning: smallest accepted sigma_min / sigma_max of the foot Jacobian.

    Returns:
        One line per leg that fails, naming the leg and the point.
    """
    from hexdyn.kinematics import leg_kinematics

    kins = kinematics or leg_kinematics(robot)
    nominal = nominal_feet_body(robot, plan)
    problems = []
    for i, kin in enumerate(kins):
        stroke = np.linspace(-0.5, 0.5, 7)[:, None] * np.array([plan.stroke_m, 0.0, 0.0])
        support = nominal[i] + stroke
        # the swing planner's outward axis (:func:`leg_axes`), back in the body frame
        outward = np.asarray(kin.hip_rotation_body, dtype=float) @ leg_axes(kin)[1]
        middle = (
            nominal[i]
            + np.array([0.0, 0.0, plan.swing.step_height_m])
            + plan.swing.lateral_offset_m * outward
        )
        points = np.vstack([support, middle])
        labels = [f"support point x {u:+.3f} m" for u in stroke[:, 0]] + ["swing middle"]
        ok = kin.reachable(kin.body_to_leg(points))
        if not np.all(ok):
            k = int(np.flatnonzero(~ok)[0])
            coords = ", ".join(f"{c:.3f}" for c in points[k])
            problems.append(
                f"leg {kin.leg.number} ({kin.leg.name}): {labels[k]} ({coords}) m (body frame) "
                "is out of reach"
            )
            continue
        if min_conditioning > 0.0:
            worst = _conditioning(kin, kin.body_to_leg(points))
            if worst < min_conditioning:
                problems.append(
                    f"leg {kin.leg.number} ({kin.leg.name}): the leg is nearly stretched or "
                    f"folded (Jacobian conditioning {worst:.3f} < {min_conditioning})"
                )
    return problems


def deepest_reach(robot: Robot, kins: tuple[LegKinematics, ...]) -> np.ndarray:
    """Per leg, about the largest depth of the foot below its hip, m, (n_legs,).

    The foot is sent to a point far below its stance; the least-squares IK stops at the
    reachable point nearest to it (within the joint limits), whose depth is taken (in closed
    form for a :class:`~hexdyn.kinematics.pair.ParallelPairLeg`). A DH leg is scanned instead.
    """
    from hexdyn.kinematics.numeric import NumericLeg
    from hexdyn.kinematics.pair import ParallelPairLeg

    stance = stance_feet_body(robot)
    out = np.zeros(len(kins))
    for i, kin in enumerate(kins):
        hip_z = float(kin.hip_position_body[2])
        if isinstance(kin, NumericLeg):
            far = stance[i].copy()
            far[2] = hip_z - 3.0 * kin.reach_m
            q = kin.nearest_q(kin.body_to_leg(far)) if isinstance(kin, ParallelPairLeg) else None
            if q is None:
                q = kin.solve(kin.body_to_leg(far)).q[0]
            out[i] = hip_z - float(kin.fk_body(q)[2])
            continue
        depths = np.linspace(0.02, 1.5, 150) * kin.reach_m
        points = np.repeat(stance[i][None, :], depths.size, axis=0)
        points[:, 2] = hip_z - depths
        ok = kin.reachable(kin.body_to_leg(points))
        out[i] = float(depths[ok].max()) if np.any(ok) else 0.0
    if np.any(out <= 0.0):
        i = int(np.flatnonzero(out <= 0.0)[0])
        leg = kins[i].leg
        raise ModelError(
            f"leg {leg.number} ({leg.name}) cannot reach below its hip; give the stance in a "
            "leg map (docs/legmap.md)"
        )
    return out


def _own_stance(robot: Robot) -> np.ndarray:
    """(n_legs,) whether each leg's stance is the leg map's or the neutral pose's."""
    given = np.array([leg.nominal_foot_body is not None for leg in robot.legs], dtype=bool)
    return given | neutral_is_stance(robot)


def _is_paper_like(robot: Robot, kins: tuple[LegKinematics, ...]) -> bool:
    from hexdyn.kinematics import DHLeg

    if robot.stance != type(robot.stance)() or not all(isinstance(k, DHLeg) for k in kins):
        return False
    if any(leg.nominal_foot_body is not None for leg in robot.legs):
        return False
    return not plan_problems(robot, GaitPlan(), kins)


def _scaled_paper_plan(robot: Robot, kins: tuple[LegKinematics, ...]) -> GaitPlan | None:
    """The paper's walk scaled to a variant of its hexapod (closed-form DH legs), or None.

    An insect leg's neutral pose (stretched sideways) is no stance, so a DH variant walks like
    the paper's robot, with every length scaled by its femur + tibia over the paper's 0.215 m:
    the foot ``a_1 + (a_2 + a_3) / 2`` out from the hip, 0.651 (a_2 + a_3) below it, the
    paper's stroke, step height and lateral offset in proportion, the paper's 6 s cycle and ramp.
    """
    from hexdyn.kinematics import DHLeg


    if robot.stance != type(robot.stance)() or not all(
        isinstance(k, DHLeg) and k.closed_form for k in kins
    ):
        return None
    if any(leg.nominal_foot_body is not None for leg in robot.legs):
        return None
    a1 = min(float(k.a_m[0]) for k in kins)  # type: ignore[union-attr]
    length = min(float(k.a_m[1] + k.a_m[2]) for k in kins)  # type: ignore[union-attr]
    scale = length / 0.215
    hip_z = max(float(k.hip_position_body[2]) for k in kins)
    plan = GaitPlan(
        stroke_m=round(0.14 * scale, 4),
        body_height_m=round(0.14 * scale - hip_z, 4),
        peak_speed_mps=None,
        foot_reach_m=round(a1 + 0.5 * length, 4),
        swing=SwingParams(
            step_height_m=round(0.025 * scale, 4),
            lateral_offset_m=round(0.037 * scale, 4),
            middle_velocity="cartesian",
        ),
    )
    for _ in range(6):
        if not plan_problems(robot, plan, kins, min_conditioning=MIN_CONDITIONING):
            return plan
        plan = replace(plan, stroke_m=round(0.8 * plan.stroke_m, 4))
    return None


def default_plan(robot: Robot) -> GaitPlan:
    """Walking options a robot's legs can reach.

    For the paper's hexapod (closed-form DH legs that reach the paper's stance, no leg-map
    stance) this is the paper's ``GaitPlan()``; for a variant of it whose legs do not reach that
    stance, the paper's walk scaled to its legs. For any other robot:

    * the nominal stance (``foot_reach_m=None``, :func:`stance_feet_body`) comes from the leg
      map, else the neutral pose where it is a stance (legs hanging or bent down), else the
      legs' workspace (legs straight out at zero, :func:`workspace_feet_body`);
    * ``body_height_m``: the leg map's, else the mean height of the leg map's nominal feet,
      else the workspace stance's depth (then 0.9 and 0.8 of it), else :data:`HEIGHT_FRACTION`
      (then 0.7, 0.6, 0.5) of the highest hip's height above the ground at which the shortest
      leg is stretched below its stance. Heights are the hips' above the ground: where the
      root link is (the trunk's centre, the ground) does not change the stance;
    * ``stroke_m`` and ``step_height_m``: the leg map's, else :data:`STROKE_FRACTION` and
      :data:`STEP_FRACTION` of the hips' height above the ground (the stroke at most 0.6 of the
      spacing of neighbouring hips on a side), shrunk until every leg reaches every support
      point and the swing apex with a well-conditioned Jacobian (:func:`plan_problems`);
    * ``cycle_time_s``: the leg map's, else ``8 sqrt(hip height / g)`` (about 1.3 s for Solo);
    * the body's trapezoidal profile with the paper's ramp fraction (``peak_speed_mps=None``),
      no lateral offset of the swing and the Cartesian middle velocity (the paper's joint
      velocities belong to its leg).

    Args:
        robot: the robot.

    Returns:
        The :class:`~hexdyn.motion.GaitPlan`.

    Raises:
        ModelError: a leg does not have 3 joints (the planner needs a square foot Jacobian), or
            no reachable plan was found (the message says what to set in the leg map).
    """
    require_robot(robot, "default_plan", floating_base=True)
    from hexdyn.kinematics import leg_kinematics


    kins = leg_kinematics(robot)
    if _is_paper_like(robot, kins):
        return GaitPlan()
    scaled = _scaled_paper_plan(robot, kins)
    if scaled is not None:
        return scaled
    for kin in kins:
        if kin.leg.n_joints != PLANNER_JOINTS_PER_LEG:
            raise ModelError(
                f"leg {kin.leg.number} ({kin.leg.name}) has {kin.leg.n_joints} joints; the "
                f"gait planner needs legs of {PLANNER_JOINTS_PER_LEG} joints (a square foot "
                "Jacobian). Its inverse kinematics works (hexdyn.kinematics.leg_kinematics)"
            )
    given = robot.stance
    hips_z = np.array([kin.hip_position_body[2] for kin in kins])
    if given.body_height_m is not None:
        heights = [given.body_height_m]
    elif all(leg.nominal_foot_body is not None for leg in robot.legs):
        heights = [-float(np.mean([leg.nominal_foot_body[2] for leg in robot.legs]))]  # type: ignore[index]
    elif not _own_stance(robot).all():
        # the workspace stance (legs stretched out at zero): its depth, then a little higher
        stance_height = float(np.min(-stance_feet_body(robot)[:, 2]))
        heights = [round(f * stance_height, 3) for f in (1.0, 0.9, 0.8)]
    else:
        # fractions of the (highest) hip's height above the ground at which the shortest leg
        # is stretched, wherever the root link is (its origin may be on the ground)
        top = float(np.max(hips_z))
        stretched = float(np.min(deepest_reach(robot, kins) - hips_z)) + top
        heights = [round(f * stretched - top, 3) for f in (HEIGHT_FRACTION, 0.7, 0.6, 0.5)]

    spacing = _hip_spacing(robot)
    tried = []
    for height in heights:
        hip_height = float(np.min(hips_z + height))
        below = hips_below_ground(robot, height, "the leg map's body_height_m")
        if below is not None:
            if given.body_height_m is not None:
                raise ModelError(f"{robot.urdf_path.name}: {below} (docs/legmap.md)")
            tried.append(f"body height {height:.3f} m puts a hip below the ground")
            continue
        stroke = given.stroke_m or round(min(STROKE_FRACTION * hip_height, 0.6 * spacing), 3)
        step = given.step_height_m if given.step_height_m is not None else (
            round(STEP_FRACTION * hip_height, 3)
        )
        natural = 8.0 * math.sqrt(hip_height / _gravity(robot))
        cycle = given.cycle_time_s or max(0.5, round(natural, 1))
        plan = GaitPlan(
            cycle_time_s=cycle,
            stroke_m=stroke,
            body_height_m=height,
            peak_speed_mps=None,
            foot_reach_m=None,
            swing=SwingParams(
                step_height_m=step, lateral_offset_m=0.0, middle_velocity="cartesian"
            ),
        )
        fixed = given.stroke_m is not None and given.step_height_m is not None
        for _ in range(1 if fixed else 8):
            problems = plan_problems(robot, plan, kins, min_conditioning=MIN_CONDITIONING)
            if not problems:
                return plan
            tried.append(
                f"height {plan.body_height_m:.3f} m, stroke {plan.stroke_m:.3f} m, step "
                f"{plan.swing.step_height_m:.3f} m: {problems[0]}"
            )
            plan = replace(
                plan,
                stroke_m=given.stroke_m or round(0.8 * plan.stroke_m, 4),
                swing=replace(
                    plan.swing,
                    step_height_m=(
                        given.step_height_m
                        if given.step_height_m is not None
                        else round(0.8 * plan.swing.step_height_m, 4)
                    ),
                ),
            )
        if given.body_height_m is not None:
            break
    raise ModelError(
        f"no reachable default walking plan for {robot.urdf_path.name}; set body_height_m, "
        "stroke_m and step_height_m in the leg map's [stance] (docs/legmap.md). Tried:\n  "
        + "\n  ".join(tried[-6:])
    )


def _hip_spacing(robot: Robot) -> float:
    """The smallest x distance between neighbouring hips on one side, m (inf if none)."""
    best = math.inf
    for side in ("left", "right", "center"):
        xs = sorted(leg.hip_position_body[0] for leg in robot.legs if leg.side == side)
        for a, b in itertools.pairwise(xs):
            if b - a > 1e-9:
                best = min(best, b - a)
    return best


__all__ = [
    "check_hips_above_ground",
    "default_plan",
    "hips_below_ground",
    "neutral_feet_body",
    "nominal_feet_body",
    "plan_problems",
    "stance_feet_body",
    "trunk_centre_body",
]
