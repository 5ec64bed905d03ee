"""How a robot walks: the options of a gait's motion, as one validated value (SI units)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

from hexdyn._checks import finite_float, positive_float
from hexdyn.errors import InputError, ParameterError
from hexdyn.trajectory import SWING_SPACES, SwingParams

#: Lateral body sways of :class:`GaitPlan`.
SWAY_MODES = ("auto", "none", "diagonal")
#: Turn directions of :class:`GaitPlan`, seen from above.
TURN_DIRECTIONS = ("left", "right")


@dataclass(frozen=True)
class GaitPlan:
    """How the robot walks: the paper's straight walk by default (SI units).

    Attributes:
        cycle_time_s: gait cycle time T, s (the paper: 6 s).
        stroke_m: distance a support foot travels backwards relative to the body, m (0.14 m).
        body_height_m: height of the body frame's origin (the root link's) above the ground,
            m (0.13 m); any finite number: it may be 0 or negative where the root link's
            origin lies below the hips (a ``base_footprint`` on the ground, a trunk link whose
            origin is at its feet's level). What must hold is that the hips stand above the
            ground (:func:`~hexdyn.motion.plan_motion` checks it and names their height).
        body_profile: ``"trapezoidal"`` (the paper's), ``"smooth"`` or ``"constant"``.
        peak_speed_mps: the trapezoid's peak speed, m/s (0.056 m/s; None: the profile's default
            ramp).
        foot_reach_m: lateral distance of the nominal foot from the hip, m (0.193 m; None: the
            feet of the robot's neutral pose, lowered to the ground; see :mod:`hexdyn.stance`).
        foot_x_m: forward offset of the middle of the stroke from the hip, leg frame, m (0).
        swing: the swing's shape (step height, outward offset, middle velocity).
        swing_space: ``"joint"`` (the paper's quintic in joint space) or ``"cartesian"`` (the
            foot follows a quintic in Cartesian space through the same three points, with
            inverse kinematics at every swing sample).
        support_mode: ``"exact"`` (IK at every sample) or ``"paper"`` (least-squares fit).
        support_fit_degree: degree of the paper mode's polynomial (6, as in Table 4).
        support_fit_points: IK points of the paper mode's fit (31).
        branch: IK branch, ``"knee_up"`` (the paper's) or ``"knee_down"``.
        sway: lateral body sway. ``"diagonal"``: during each support phase the body centre
            follows the line through the two support footholds (``y`` of the line at the
            body's ``x``), which needs exactly two feet in support at every instant, on
            opposite sides of the body path, with the path between them (a trot's diagonal
            pairs); ``"none"``: the body stays at ``y = 0``; ``"auto"`` (default): the diagonal
            sway where the gait allows it (the trot), none otherwise (the hexapod gaits, the
            pace, the crawl). The footholds are placed from the un-swayed path either way.
            Turning has no sway (``"auto"`` gives none, ``"diagonal"`` is refused).
        ground_slope_deg: the ground plane's slope, degrees, in [0, 90) (0: level). The feet
            land on the plane, the friction cones' normal is its normal and the body keeps
            ``body_height_m`` above it along the normal, parallel to it (lean it with
            ``body_rpy_deg``); see :mod:`hexdyn.terrain`.
        ground_heading_deg: the world direction the plane rises towards, degrees from world x
            (the body starts facing x: 0 walks uphill, 180 downhill, 90 across with the
            uphill side on the left).
        heading_deg: the walking direction in the body frame, degrees from the body's x
            towards its y (0 forwards, 90 crab walking to the left); the body does not turn
            to it.
        turn_radius_m: None (a straight walk) or the radius of the body's arc, m, >= 0 (0:
            turning on the spot); the body's heading stays tangent to the arc
            (:mod:`hexdyn.trajectory.path`). Turning and crab walking scale the stroke so that
            no support foot travels more than ``stroke_m`` relative to the body, and shrink
            it further where a support foot would leave its leg's reach (the motion's
            ``notes`` say by how much).
        turn_direction: ``"left"`` (counterclockwise seen from above) or ``"right"``.
        body_rpy_deg: the body's roll, pitch and yaw offsets from the path's pose, degrees,
            about the body's x, y and z (applied z then y then x); the feet stay where the
            path puts them.
        body_rpy_end_deg: None (the offsets stay ``body_rpy_deg``) or the offsets reached at
            the end of the first cycle by a smooth (quintic, rest to rest) set-point change.
        body_height_end_m: None or the body height reached at the end of the first cycle by
            the same smooth change, m (finite, like ``body_height_m``: the hips must stay
            above the ground).
        payload_kg: an extra mass carried by the trunk, kg, >= 0 (:mod:`hexdyn.payload`).
        payload_com_m: the payload's centre in the body frame, m, (3,).
        payload_inertia_kgm2: None (a point mass) or its rotational inertia about its centre,
            body axes, kg m^2: ``(Ixx, Iyy, Izz)`` or ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)``.
    """

    cycle_time_s: float = 6.0
    stroke_m: float = 0.14
    body_height_m: float = 0.13
    body_profile: str = "trapezoidal"
    peak_speed_mps: float | None = 0.056
    foot_reach_m: float | None = 0.193
    foot_x_m: float = 0.0
    swing: SwingParams = field(default_factory=SwingParams)
    support_mode: str = "exact"
    support_fit_degree: int = 6
    support_fit_points: int = 31
    branch: str = "knee_up"
    sway: str = "auto"
    swing_space: str = "joint"
    ground_slope_deg: float = 0.0
    ground_heading_deg: float = 0.0
    heading_deg: float = 0.0
    turn_radius_m: float | None = None
    turn_direction: str = "left"
    body_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_rpy_end_deg: tuple[float, float, float] | None = None
    body_height_end_m: float | None = None
    payload_kg: float = 0.0
    payload_com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_inertia_kgm2: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.swing_space not in SWING_SPACES:
            raise InputError(
                f"unknown swing space {self.swing_space!r}; valid: {', '.join(SWING_SPACES)}"
            )
        if self.sway not in SWAY_MODES:
            raise InputError(f"unknown sway {self.sway!r}; valid: {', '.join(SWAY_MODES)}")
        for name in ("cycle_time_s", "stroke_m"):
            positive_float(name, getattr(self, name))
        finite_float("body_height_m", self.body_height_m, " m")
        check_motion_options(self)

    @property
    def turns(self) -> bool:
        """Whether the body walks an arc or turns on the spot."""
        return self.turn_radius_m is not None

    @property
    def posed(self) -> bool:
        """Whether the body rotates relative to its path frame: heading, turn or posture."""
        return (
            self.heading_deg != 0.0
            or self.turns
            or any(v != 0.0 for v in self.body_rpy_deg)
            or self.body_rpy_end_deg is not None
            or self.body_height_end_m is not None
        )


def _vector(name: str, value: object, size: tuple[int, ...], unit: str) -> tuple[float, ...]:
    """``value`` as a tuple of finite floats of one of the ``size`` lengths, or InputError."""
    try:
        values = tuple(float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{name} must be {' or '.join(map(str, size))} numbers ({unit}), got {value!r}"
        ) from exc
    if len(values) not in size or not all(math.isfinite(v) for v in values):
        raise InputError(
            f"{name} must be {' or '.join(map(str, size))} finite numbers ({unit}), "
            f"got {value!r}"
        )
    return values


def check_motion_options(plan: GaitPlan) -> None:
    """Check (and normalize to floats and tuples) the slope, turn, posture and payload options.

    Raises:
        ParameterError: a number is NaN, inf or out of its range (the message gives the range).
        InputError: an unknown turn direction or a vector of the wrong length.
    """
    put = partial(object.__setattr__, plan)
    slope = finite_float("ground_slope_deg", plan.ground_slope_deg, " deg")
    if not 0.0 <= slope < 90.0:
        raise ParameterError(
            "ground_slope_deg",
            plan.ground_slope_deg,
            f"ground_slope_deg must be in [0, 90) degrees, got {plan.ground_slope_deg!r}; "
            "point the slope the other way with ground_heading_deg",
        )
    put("ground_slope_deg", slope)
    for name in ("ground_heading_deg", "heading_deg"):
        put(name, finite_float(name, getattr(plan, name), " deg"))
    if plan.turn_radius_m is not None:
        radius = finite_float("turn_radius_m", plan.turn_radius_m, " m")
        if radius < 0.0:
            raise ParameterError(
                "turn_radius_m",
                plan.turn_radius_m,
                f"turn_radius_m must be >= 0 m (0: on the spot), got {plan.turn_radius_m!r}; "
                "turn the other way with turn_direction='right'",
            )
        put("turn_radius_m", radius)
    if plan.turn_direction not in TURN_DIRECTIONS:
        raise InputError(
            f"unknown turn direction {plan.turn_direction!r}; valid: {', '.join(TURN_DIRECTIONS)}"
        )
    put("body_rpy_deg", _vector("body_rpy_deg", plan.body_rpy_deg, (3,), "deg"))
    if plan.body_rpy_end_deg is not None:
        put("body_rpy_end_deg", _vector("body_rpy_end_deg", plan.body_rpy_end_deg, (3,), "deg"))
    for rpy in (plan.body_rpy_deg, plan.body_rpy_end_deg or (0.0, 0.0, 0.0)):
        if max(abs(rpy[0]), abs(rpy[1])) >= 90.0:
            raise InputError(
                f"body roll and pitch must be within (-90, 90) degrees, got {rpy}"
            )
    if plan.body_height_end_m is not None:
        put("body_height_end_m", finite_float("body_height_end_m", plan.body_height_end_m, " m"))
    mass = finite_float("payload_kg", plan.payload_kg, " kg")
    if mass < 0.0:
        raise ParameterError(
            "payload_kg", plan.payload_kg, f"payload_kg must be >= 0 kg, got {plan.payload_kg!r}"
        )
    put("payload_kg", mass)
    put("payload_com_m", _vector("payload_com_m", plan.payload_com_m, (3,), "m"))
    if plan.payload_inertia_kgm2 is not None:
        put(
            "payload_inertia_kgm2",
            _vector("payload_inertia_kgm2", plan.payload_inertia_kgm2, (3, 6), "kg m^2"),
        )
        from hexdyn.payload import Payload

        Payload.of_plan(plan)  # a physical inertia


__all__ = ["SWAY_MODES", "TURN_DIRECTIONS", "GaitPlan", "check_motion_options"]
