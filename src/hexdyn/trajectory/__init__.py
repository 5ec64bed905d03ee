"""Trajectories: body motion, swing and support joint trajectories, polynomial tools.

Modules:
    * :mod:`hexdyn.trajectory.body`: the trunk's forward motion (trapezoidal, smooth, constant).
    * :mod:`hexdyn.trajectory.polynomial`: the swing quintic (eq. 8), least-squares fits (eq. 9),
      evaluation of polynomials and their derivatives.
    * :mod:`hexdyn.trajectory.swing`: one leg's swing (joint-space quintic or Cartesian path).
    * :mod:`hexdyn.trajectory.support`: one leg's support (exact IK or the paper's fit).
    * :mod:`hexdyn.trajectory.tables`: the paper's Tables 3 and 4 recomputed (``hexdyn tables``).

Importing this package reads no files; only :func:`coefficient_tables` loads the default robot,
and only when it is not given one.
"""

from __future__ import annotations

from hexdyn.trajectory.body import (
    PAPER_RAMP_FRACTION,
    PROFILE_KINDS,
    BodyMotion,
    BodyProfile,
    BodyTrajectory,
    ConstantVelocityProfile,
    SmoothProfile,
    TrapezoidalProfile,
    body_profile_for_gait,
)
from hexdyn.trajectory.polynomial import (
    fit_polynomial,
    poly_states,
    quintic_through,
)
from hexdyn.trajectory.support import (
    SUPPORT_MODES,
    SupportTrajectory,
    plan_support_exact,
    plan_support_paper,
)
from hexdyn.trajectory.swing import (
    MIDDLE_VELOCITY_RULES,
    SWING_SPACES,
    SwingParams,
    SwingTrajectory,
    plan_swing,
    swing_middle_point,
)
from hexdyn.trajectory.tables import CoefficientTables, coefficient_tables

__all__ = [
    "MIDDLE_VELOCITY_RULES",
    "PAPER_RAMP_FRACTION",
    "PROFILE_KINDS",
    "SUPPORT_MODES",
    "SWING_SPACES",
    "BodyMotion",
    "BodyProfile",
    "BodyTrajectory",
    "CoefficientTables",
    "ConstantVelocityProfile",
    "SmoothProfile",
    "SupportTrajectory",
    "SwingParams",
    "SwingTrajectory",
    "TrapezoidalProfile",
    "body_profile_for_gait",
    "coefficient_tables",
    "fit_polynomial",
    "plan_support_exact",
    "plan_support_paper",
    "plan_swing",
    "poly_states",
    "quintic_through",
    "swing_middle_point",
]
