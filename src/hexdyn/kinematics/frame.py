"""The leg frame: where a leg's hip sits in the body frame, and moving points between them.

Shared by every leg kinematics (closed-form DH legs and numeric legs): a leg frame is the hip's
placement in the body frame, ``p_body = hip_position_body + hip_rotation_body @ p_leg``.
"""

from __future__ import annotations

import numpy as np


class LegFrameMixin:
    """Body <-> leg frame maps of a leg kinematics class.

    The class provides ``hip_position_body`` (3,), m, ``hip_rotation_body`` (3, 3) and
    ``fk(q) -> (..., 3)``, the foot in the leg frame.
    """

    hip_position_body: np.ndarray
    hip_rotation_body: np.ndarray

    def fk(self, q: np.ndarray) -> np.ndarray:  # pragma: no cover - provided by the leg
        """Foot position in the leg frame, m, (..., 3)."""
        raise NotImplementedError

    def fk_body(self, q: np.ndarray) -> np.ndarray:
        """Foot position in the body frame, m, (..., 3)."""
        return self.leg_to_body(self.fk(q))

    def leg_to_body(self, p_leg: np.ndarray) -> np.ndarray:
        """Leg-frame points (..., 3) to the body frame."""
        return self.hip_position_body + np.asarray(p_leg) @ self.hip_rotation_body.T

    def body_to_leg(self, p_body: np.ndarray) -> np.ndarray:
        """Body-frame points (..., 3) to the leg frame."""
        return (np.asarray(p_body) - self.hip_position_body) @ self.hip_rotation_body
