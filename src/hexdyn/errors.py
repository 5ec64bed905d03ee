"""The one exception tree of hexdyn.

Every error hexdyn raises derives from :class:`HexdynError`. Messages name the bad value,
the valid range and what to do about it. Errors from Pinocchio, xacro or a QP solver are
re-raised as hexdyn errors ``from`` the original exception.

A message about several items (the chains examined, the links with implausible inertias) is
a head line and one line per item (:func:`item_list`); :func:`message_lines` splits any message
into the lines a command prints.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class HexdynError(Exception):
    """Root of every error hexdyn raises."""


class ParameterError(HexdynError, ValueError):
    """A robot or analysis parameter is outside its valid range.

    Attributes:
        name: the parameter's name, e.g. ``"tibia_length"``.
        value: the value that was given.
    """

    def __init__(self, name: str, value: object, message: str) -> None:
        self.name = name
        self.value = value
        super().__init__(message)


class ModelError(HexdynError):
    """A robot description cannot be used: no legs, bad inertia, unknown frame, ..."""


class KinematicsError(HexdynError):
    """Base of the errors of leg kinematics."""


class UnreachableTarget(KinematicsError):
    """A foot target lies outside a leg's workspace.

    Attributes:
        leg: the leg's number (1-based, paper order) or name.
        target: the target foot position, m, in the frame the message names.
        miss_m: how far the target is from the nearest reachable point, m.
        time_s: the time of the sample, s, when the target comes from a trajectory.
    """

    def __init__(
        self,
        leg: int | str,
        target: Sequence[float] | np.ndarray,
        miss_m: float,
        message: str,
        time_s: float | None = None,
    ) -> None:
        self.leg = leg
        self.target = np.asarray(target, dtype=float)
        self.miss_m = float(miss_m)
        self.time_s = time_s
        super().__init__(message)


class JointLimitError(KinematicsError):
    """An inverse-kinematics solution lies outside a joint's limits.

    Attributes:
        joint: the joint's name.
        value_rad: the angle (rad) of the solution.
        lower_rad, upper_rad: the joint's limits (rad).
    """

    def __init__(
        self, joint: str, value_rad: float, lower_rad: float, upper_rad: float, message: str
    ) -> None:
        self.joint = joint
        self.value_rad = float(value_rad)
        self.lower_rad = float(lower_rad)
        self.upper_rad = float(upper_rad)
        super().__init__(message)


class ConvergenceError(KinematicsError):
    """A numeric inverse kinematics did not converge."""


class GaitError(HexdynError):
    """A gait pattern, schedule or body motion is invalid."""


class TrajectoryError(HexdynError):
    """A trajectory cannot be planned (bad sampling rate, bad boundary conditions, ...)."""


class InputError(HexdynError, ValueError):
    """An array has the wrong shape, contains NaN/inf, or a choice is unknown."""


class InputTypeError(InputError, TypeError):
    """A public function got an object of the wrong type (a path where a Robot is expected, ...).

    It is an :class:`InputError` (so a ``HexdynError``) and a ``TypeError``, so code that
    catches either sees it.
    """


class SolverError(HexdynError):
    """A QP solver is unknown, not installed, or failed."""


class InfeasibleContact(HexdynError):
    """The contact forces cannot balance the required wrench within the friction cones.

    Raised only where the caller asked for strictness; the analysis pipeline records the
    status per sample instead.
    """


class OutputError(HexdynError):
    """A result file cannot be written (folder missing and not creatable, no permission, ...)."""


class ViewerError(HexdynError):
    """The Meshcat replay cannot start or export (not installed, no free port, ...)."""


class SchedulerError(HexdynError):
    """A sweep's Dask scheduler cannot be reached (bad address, no answer within the timeout)."""


#: How :func:`item_list` starts each item's line.
ITEM_INDENT = "  - "


def item_list(head: str, items: Sequence[str]) -> str:
    r"""A message of a head line and one line per item.

    Args:
        head: what is wrong as a whole (no trailing colon).
        items: the items, each one line (newlines inside an item are replaced by spaces).

    Returns:
        ``"head:\n  - item 1\n  - item 2"`` (``head`` alone without items).
    """
    if not items:
        return head
    lines = (" ".join(str(item).split()) for item in items)
    return f"{head.rstrip(':')}:" + "".join(f"\n{ITEM_INDENT}{line}" for line in lines)


def message_lines(error: BaseException | str) -> list[str]:
    """The lines of an error's message, blank lines dropped and trailing spaces cut."""
    lines = [line.rstrip() for line in str(error).strip().splitlines()]
    return [line for line in lines if line.strip()] or [type(error).__name__]


__all__ = [
    "ConvergenceError",
    "GaitError",
    "HexdynError",
    "InfeasibleContact",
    "InputError",
    "InputTypeError",
    "JointLimitError",
    "KinematicsError",
    "ModelError",
    "OutputError",
    "ParameterError",
    "SchedulerError",
    "SolverError",
    "TrajectoryError",
    "UnreachableTarget",
    "ViewerError",
    "item_list",
    "message_lines",
]
