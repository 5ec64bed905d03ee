"""A body sway the whole robot can carry: planned on its full dynamics, legs included.

The planner's own sway (``GaitPlan.sway = "auto"``) balances a point mass at the trunk's
origin: on the trot's two feet the trunk follows the support diagonal, in the crawl the trunk's
ZMP stays in the middle half of each support triangle (:mod:`hexdyn.trajectory.balance`). The
whole robot differs from that point: its centre of mass is off the trunk's origin (the legs, an
off-centre trunk), and the swinging legs' inertia adds moments. :func:`whole_body_sway` plans
the sway on the whole robot's dynamics instead, the base rows of Pinocchio's RNEA (the wrench the
feet must apply, the same the whole-body force model distributes):

1. plan the motion at the sway's knots (one cycle; the analysis' sample instants);
2. RNEA at every knot: the contact wrench; on two feet its moment about their line, on three
   or more its ZMP against the middle half of the polygon's chord;
3. the lateral ZMP shift each knot needs, divided by the share ``alpha`` of the robot that
   follows the trunk (1 at first, then the secant of the last step), added to the shifts
   collocated so far, and the sway's correction solved again
   (:func:`~hexdyn.trajectory.balance.solve_sway_correction`);

until every knot is within :data:`TOLERANCE_M` (or :data:`MAX_ITERATIONS`). Each iteration
costs one plan and one RNEA per knot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hexdyn.dynamics import rnea_rows
from hexdyn.gait import GaitPattern
from hexdyn.kinematics import LegKinematics
from hexdyn.model.robot import Robot
from hexdyn.model.scratch import pinocchio_data
from hexdyn.motion import Motion, plan_motion
from hexdyn.plan import GaitPlan
from hexdyn.trajectory import body_profile_for_gait
from hexdyn.trajectory.balance import (
    BalancedSway,
    acceleration_breaks,
    phase_starts,
    solve_sway_correction,
    support_line_moment,
    sway_knots,
    zmp_on_ground,
    zmp_shift_needed,
)
from hexdyn.trajectory.body import DiagonalSway
from hexdyn.zmp import base_wrench_world, support_ground_z

#: The sway is balanced when no knot needs its ZMP moved by more than this, m.
TOLERANCE_M = 2e-5

#: Most corrections of one sway.
MAX_ITERATIONS = 8


@dataclass(frozen=True)
class SwayBalance:
    """How a whole-body sway was reached.

    Attributes:
        iterations: the corrections made (0: the planner's own sway already balanced).
        shift_m: the largest lateral ZMP shift a knot still needs, m, after each plan
            (the first: the planner's own sway).
        alpha: the share of the robot found to follow the trunk sideways.
    """

    iterations: int
    shift_m: tuple[float, ...]
    alpha: float


def rnea_base_rows(robot: Robot, motion: Motion) -> np.ndarray:
    """(N, 6) the free flyer's rows of Pinocchio's ``rnea`` at every sample of a motion.

    The wrench the feet must apply on the robot, base frame: force (N), moment about the base
    origin (N·m).
    """
    return rnea_rows(robot.model, motion.q, motion.v, motion.a)[:, :6]


def _needed(robot: Robot, motion: Motion, com_above_base_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sample the lateral ZMP shift needed (m) and the pendulum's tau (s^2)."""
    force, moment = base_wrench_world(motion.q, rnea_base_rows(robot, motion))
    feet, down = motion.foot_targets_world, motion.contact
    ground = support_ground_z(feet, down)
    zmp = zmp_on_ground(force, moment, motion.q[:, :3], ground)
    line, gain = support_line_moment(force, moment, motion.q[:, :3], feet, down)
    shift = zmp_shift_needed(zmp, feet, down, line, gain)
    mass = robot.total_mass_kg
    tau = (motion.q[:, 2] + com_above_base_m - ground) * mass / np.maximum(force[:, 2], 1e-9)
    return np.nan_to_num(shift), np.clip(tau, 0.0, None)


def whole_body_sway(
    robot: Robot,
    pattern: GaitPattern,
    plan: GaitPlan,
    rate_hz: float,
    *,
    kinematics: tuple[LegKinematics, ...] | None = None,
) -> tuple[DiagonalSway | None, SwayBalance]:
    """The lateral sway that balances the whole robot's dynamics on its support feet.

    Only for ``plan.sway == "auto"``, gaits the planner sways (the trot's diagonal pairs, a
    quadruped's crawl) and walks without a heading, turn or posture change (``plan.posed``:
    their stroke is shrunk to keep the feet in reach with the planner's own sway); otherwise
    the planner's own sway (or None) is returned unchanged. Two feet: the ZMP on their line at
    every knot; three or more: inside the middle half of the chord.

    Args:
        robot: a floating-base robot.
        pattern: the gait.
        plan: the walking options.
        rate_hz: the analysis' sampling rate (the knots are its sample instants), Hz.
        kinematics: per-leg kinematics, as :func:`~hexdyn.motion.plan_motion`.

    Returns:
        The sway for ``plan_motion(..., body_sway=...)`` (None: the planner's own, which is
        no sway there) and how it was reached.

    Raises:
        UnreachableTarget, TrajectoryError: as :func:`~hexdyn.motion.plan_motion`.
    """
    if plan.sway != "auto" or pattern.n_legs != 4:  # the planner sways no other gait
        return None, SwayBalance(0, (), 1.0)
    if plan.posed:  # a heading, turn or posture: the stroke is fitted to the planner's sway
        return None, SwayBalance(0, (), 1.0)
    period = plan.cycle_time_s
    peak = plan.peak_speed_mps if plan.body_profile != "constant" else None
    profile = body_profile_for_gait(
        pattern, period, plan.stroke_m, kind=plan.body_profile, peak_speed_mps=peak
    )  # the planner's, for the instants where the body's acceleration jumps
    breaks = acceleration_breaks(profile, period)
    knots = sway_knots(phase_starts(pattern, period), period, rate_hz, breaks)

    def plan_at(sway: DiagonalSway | None) -> Motion:
        return plan_motion(
            robot, pattern, rate_hz=rate_hz, plan=plan, kinematics=kinematics,
            body_sway=sway, times_s=knots.sample_s,
        )

    motion = plan_at(None)
    base = motion.sway
    if base is None:
        return None, SwayBalance(0, (), 1.0)
    com = pin.centerOfMass(robot.model, pinocchio_data(robot.model), motion.q[0])
    # the pendulum model's height, from the first sample; the iterations correct the rest
    com_above_base = float(com[2] - motion.q[0, 2])
    shift, tau = _needed(robot, motion, com_above_base)
    history = [float(np.abs(shift).max())]
    if history[-1] <= TOLERANCE_M:
        return base, SwayBalance(0, tuple(history), 1.0)
    if isinstance(base, BalancedSway):
        lines: DiagonalSway | None = None
        rho = base.correction.rho_m.copy()
    else:
        lines, rho = base, np.zeros(len(knots.sample_s))
    alpha, sway = 1.0, base
    for iteration in range(1, MAX_ITERATIONS + 1):
        step = shift / alpha
        rho = rho + step
        sway = BalancedSway.on(lines, solve_sway_correction(knots, tau, rho), 0.0)
        motion = plan_at(sway)
        new_shift, tau = _needed(robot, motion, com_above_base)
        history.append(float(np.abs(new_shift).max()))
        if history[-1] <= TOLERANCE_M:
            return sway, SwayBalance(iteration, tuple(history), alpha)
        # the secant: the ZMP moved by (shift - new_shift) for a collocated step of shift/alpha
        moved = float(np.dot(shift - new_shift, shift)) / max(float(np.dot(shift, shift)), 1e-300)
        alpha = float(np.clip(alpha * moved, 0.3, 1.5))
        shift = new_shift
    return sway, SwayBalance(MAX_ITERATIONS, tuple(history), alpha)


__all__ = [
    "MAX_ITERATIONS",
    "TOLERANCE_M",
    "SwayBalance",
    "whole_body_sway",
]
