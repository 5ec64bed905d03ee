"""The analysis pipeline: gait motion -> dynamics terms -> foot forces -> joint torques.

``analyze`` answers the paper's question for a robot and a gait, sample by sample, in chunks so
that memory stays bounded on long runs.

Force models:
    * ``"paper"``: eq. 11. Legs massless; the body wrench from the total mass at the body's
      centre, gravity and the body's acceleration; minimum-norm least squares.
    * ``"qp"``: the same wrench, distributed by a QP with linearized friction cones and bounds
      on the normal force; no force on swing feet.
    * ``"whole-body"``: the wrench the floating-base dynamics of the whole robot needs (the base
      rows of RNEA, legs' inertia included), distributed by the same QP.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexdyn.contact import (
    STATUS_NAMES,
    contact_map,
    distribute_forces,
    paper_body_wrench,
    resolve_force_solver,
)
from hexdyn.dynamics import DynamicsTerms, compute_dynamics_terms
from hexdyn.errors import InputError, ParameterError
from hexdyn.model.robot import Robot
from hexdyn.motion import GaitPlan, Motion, plan_motion, resolve_gait
from hexdyn.result import GaitAnalysis
from hexdyn.stability import stability_over_time
from hexdyn.torques import torques_from_terms

FORCE_MODELS = ("paper", "qp", "whole-body")
Progress = Callable[[str], None]


@dataclass(frozen=True)
class ForceOptions:
    """How foot forces are distributed (see :mod:`hexdyn.contact`).

    Attributes:
        model: ``"paper"``, ``"qp"`` or ``"whole-body"``.
        mu: friction coefficient (> 0) of the cones; not used by ``"paper"``.
        n_facets: facets of each linearized friction cone, >= 3.
        pyramid: ``"inner"`` (inscribed, conservative) or ``"outer"``.
        f_min_N: smallest normal force of a support foot, N, >= 0.
        f_max_N: largest normal force of a support foot, N.
        regularization: weight of ``||f||^2`` in the QP cost.
        solver: QP solver name; None for the measured default.
        fast: closed-form least squares where no cone or bound binds, the QP elsewhere.
    """

    model: str = "qp"
    mu: float = 0.5
    n_facets: int = 4
    pyramid: str = "inner"
    f_min_N: float = 0.0
    f_max_N: float = np.inf
    regularization: float = 1e-6
    solver: str | None = None
    fast: bool = True

    def __post_init__(self) -> None:
        if self.model not in FORCE_MODELS:
            raise InputError(
                f"unknown force model {self.model!r}; valid: {', '.join(FORCE_MODELS)}"
            )
        if self.model != "paper" and not (np.isfinite(self.mu) and self.mu > 0):
            raise ParameterError(
                "mu", self.mu, f"friction coefficient mu must be > 0 (e.g. 0.5), got {self.mu}"
            )
        if self.model != "paper":
            object.__setattr__(self, "solver", resolve_force_solver(self.solver))


def _paper_wrench(robot: Robot, motion: Motion, rows: slice) -> tuple[np.ndarray, np.ndarray]:
    """Reference points (the body's centre) and the body wrench of eq. 11, (n, 3), (n, 6)."""
    body = motion.body.position_world[rows]
    acc = motion.body.acceleration_world[rows]
    wrench = paper_body_wrench(
        robot.total_mass_kg, body, acc, body, gravity_world=tuple(robot.gravity_world)
    )
    return body, wrench


def distribute_over_motion(
    robot: Robot,
    motion: Motion,
    terms: DynamicsTerms,
    rows: slice,
    options: ForceOptions,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot forces for the samples ``rows`` of a motion.

    Samples are grouped by contact pattern (which legs support); each group is solved in one
    batched call.

    Returns:
        ``foot_forces`` (n, n_legs, 3) N world, ``status`` (n,) int codes of
        :data:`hexdyn.contact.STATUS_NAMES`, ``residual`` (n,) norm of the unbalanced wrench.
    """
    contact = motion.contact[rows]
    n = contact.shape[0]
    forces = np.zeros((n, robot.n_legs, 3))
    status = np.zeros(n, dtype=np.int8)
    residual = np.zeros(n)
    feet = terms.foot_positions_world
    if options.model == "whole-body":
        wrench_all = terms.rnea[:, :6]
    else:
        reference, wrench_all = _paper_wrench(robot, motion, rows)
    patterns, group = np.unique(contact, axis=0, return_inverse=True)
    for g, pattern in enumerate(patterns):
        sel = np.flatnonzero(group.ravel() == g)
        legs = np.flatnonzero(pattern)
        if legs.size == 0:
            status[sel] = STATUS_NAMES.index("unbalanced")
            residual[sel] = np.linalg.norm(wrench_all[sel], axis=1)
            continue
        if options.model == "whole-body":
            jac_base = terms.foot_jacobians[sel][:, legs, :, :6]  # (s, k, 3, 6)
            maps = np.swapaxes(jac_base, -1, -2)  # (s, k, 6, 3): J_base^T per foot
            maps = np.concatenate(list(np.moveaxis(maps, 1, 0)), axis=-1)  # (s, 6, 3k)
        else:
            maps = contact_map(feet[sel][:, legs, :], reference[sel])
        batch = distribute_forces(
            maps,
            wrench_all[sel],
            model="paper" if options.model == "paper" else "qp",
            mu=options.mu if options.model != "paper" else None,
            n_facets=options.n_facets,
            pyramid=options.pyramid,
            f_min_N=options.f_min_N,
            f_max_N=options.f_max_N,
            regularization=options.regularization,
            solver=options.solver,
            fast=options.fast,
        )
        forces[np.ix_(sel, legs)] = batch.forces_world
        status[sel] = batch.status
        residual[sel] = batch.residual_norm
    return forces, status, residual


def analyze(
    robot: Robot | None = None,
    gait: str = "tripod",
    force_model: str = "qp",
    mu: float = 0.5,
    rate_hz: float = 100.0,
    cycles: int = 1,
    *,
    plan: GaitPlan | None = None,
    forces: ForceOptions | None = None,
    chunk_size: int = 5000,
    method: str = "fast",
    progress: Progress | None = None,
) -> GaitAnalysis:
    """Joint angles, foot forces and joint torques of a robot over a gait.

    Args:
        robot: the robot; the paper's hexapod by default.
        gait: gait name (``"tripod"``, ``"tetrapod"``, ``"ripple"``, ``"wave"``; ``"trot"``,
            ``"pace"``, ``"crawl"`` for four legs) or a :class:`hexdyn.gait.GaitPattern`.
        force_model: ``"paper"``, ``"qp"`` or ``"whole-body"``.
        mu: friction coefficient of the cones, > 0 (``"qp"``, ``"whole-body"``).
        rate_hz: sampling rate, Hz, > 0.
        cycles: number of gait cycles.
        plan: walking options (cycle time, stroke, body height, profiles, swing); the paper's
            by default.
        forces: full force options; overrides ``force_model`` and ``mu`` when given.
        chunk_size: samples per chunk of the dynamics and force stages (bounds memory).
        method: dynamics method, ``"fast"`` or ``"reference"``.
        progress: called with a short message as each stage and chunk finishes.

    Returns:
        The :class:`~hexdyn.result.GaitAnalysis`.

    Raises:
        InputError, ParameterError, SolverError, GaitError: bad options, before any work.
        UnreachableTarget, JointLimitError: the gait asks a leg for what it cannot do.
    """
    from hexdyn.model.robot import load_robot

    robot = robot if robot is not None else load_robot()
    options = forces or ForceOptions(model=force_model, mu=mu)
    if not (isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1):
        raise ParameterError("chunk_size", chunk_size, f"chunk_size must be >= 1, got {chunk_size}")
    pattern = resolve_gait(gait, robot.n_legs)
    say = progress or (lambda message: None)
    clock = time.perf_counter()

    motion = plan_motion(robot, pattern, rate_hz=rate_hz, cycles=cycles, plan=plan)
    n = len(motion.t)
    say(f"planned {n} samples of {pattern.name} ({time.perf_counter() - clock:.2f} s)")

    n_joints = len(robot.joint_names)
    foot_forces = np.zeros((n, robot.n_legs, 3))
    status = np.zeros(n, dtype=np.int8)
    residual = np.zeros(n)
    tau = np.zeros((n, n_joints))
    term_arrays = {key: np.zeros((n, n_joints)) for key in ("M", "H", "G", "F")}
    base_residual = np.zeros((n, 6 if robot.floating_base else 0))
    feet = np.zeros((n, robot.n_legs, 3))
    com = np.zeros((n, 3))
    for start in range(0, n, chunk_size):
        rows = slice(start, min(start + chunk_size, n))
        terms = compute_dynamics_terms(
            robot, motion.q[rows], motion.v[rows], motion.a[rows], method=method
        )
        f, s, r = distribute_over_motion(robot, motion, terms, rows, options)
        tau_chunk, parts = torques_from_terms(robot, terms, f)
        foot_forces[rows], status[rows], residual[rows], tau[rows] = f, s, r, tau_chunk
        for key in term_arrays:
            term_arrays[key][rows] = parts[key]
        base_residual[rows] = parts.base_residual
        feet[rows] = terms.foot_positions_world
        com[rows] = terms.com_world
        say(f"dynamics, forces and torques: {rows.stop}/{n} samples")

    stability = stability_over_time(motion.t, com, feet, motion.contact)
    labels = np.array(STATUS_NAMES, dtype=object)[status].astype(str)
    problems = int(np.count_nonzero(status))
    if problems:
        times = motion.t[status != 0]
        say(
            f"{problems} of {n} samples could not be balanced within the friction cones and "
            f"bounds (t = {times[0]:.3f} .. {times[-1]:.3f} s); best-effort forces kept"
        )
    say(f"done in {time.perf_counter() - clock:.2f} s")
    return GaitAnalysis(
        robot=robot,
        gait=pattern.name,
        force_model=options.model,
        mu=None if options.model == "paper" else float(options.mu),
        rate_hz=float(rate_hz),
        cycle_time_s=motion.plan.cycle_time_s,
        t=motion.t,
        q=motion.q,
        v=motion.v,
        a=motion.a,
        contact=motion.contact,
        foot_positions=feet,
        com=com,
        foot_forces=foot_forces,
        tau=tau,
        tau_terms=term_arrays,
        joint_names=robot.joint_names,
        force_status=labels,
        wrench_residual=residual,
        base_residual=base_residual,
        stability_margin=stability.margin_m,
        info={
            "solver": options.solver,
            "n_facets": options.n_facets,
            "pyramid": options.pyramid,
            "support_mode": motion.plan.support_mode,
            "body_profile": motion.plan.body_profile,
            "stroke_m": motion.plan.stroke_m,
            "body_height_m": motion.plan.body_height_m,
            "cycles": int(cycles),
            "continuity_q_jump_rad": float(motion.continuity["q_jump_rad"].max()),
            "continuity_v_jump_rad_s": float(motion.continuity["v_jump_rad_s"].max()),
            "dynamics_method": method,
        },
    )
