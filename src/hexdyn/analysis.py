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

import dataclasses
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

from hexdyn._checks import require_robot, sample_count
from hexdyn.balance import whole_body_sway
from hexdyn.contact import STATUS_NAMES, ForceOptions, contact_map, distribute_forces
from hexdyn.dynamics import DynamicsTerms, compute_dynamics_terms
from hexdyn.errors import InputError, ParameterError
from hexdyn.gait import GaitPattern
from hexdyn.model.robot import Robot
from hexdyn.motion import Motion, motion_info, plan_motion, resolve_gait
from hexdyn.payload import Payload, body_point_world, payload_offset_world, with_payload
from hexdyn.plan import GaitPlan
from hexdyn.result import SAMPLE_FIELDS, GaitAnalysis
from hexdyn.stability import contact_groups, support_margins, support_polygons, support_sets
from hexdyn.stance import default_plan, trunk_centre_body
from hexdyn.torques import TERM_NAMES, torques_from_terms
from hexdyn.trajectory.body import DiagonalSway
from hexdyn.zmp import ZMP_TOLERANCE_M, dynamic_margins

Progress = Callable[[str], None]

#: Samples a chunk of :func:`iter_analysis` by default: about 16 MB of the hexapod's arrays.
CHUNK_SAMPLES = 5000

#: What the progress messages say of the samples of each status of :data:`STATUS_NAMES`.
_STATUS_NOTES = (
    "",
    "could not be balanced within the friction cones and bounds; best-effort forces kept",
    "were not solved by the QP solver; forces projected into the cones kept",
    "have non-finite forces or residuals (overflow: check the masses and accelerations)",
)


def _paper_wrench(robot: Robot, motion: Motion, rows: slice) -> tuple[np.ndarray, np.ndarray]:
    """Reference points (the body's centre) and the body wrench of eq. 11, (n, 3), (n, 6).

    :func:`~hexdyn.contact.paper_body_wrench` with the moments taken about the body's centre
    (the root's origin, or the hips' centroid where that origin is not at the trunk,
    :func:`~hexdyn.stance.trunk_centre_body`), where its mass is: ``f_req = m (a - g)`` (N),
    zero moment (N·m). With a payload that centre is moved towards it, and ``a`` is that
    point's acceleration (the body's rotation included).

    Raises:
        InputError: the body's position or acceleration holds NaN or inf.
    """
    body = motion.body.position_world[rows]
    acc = motion.body.acceleration_world[rows]
    # the mass is read from the model once per robot (it sums every body's inertia)
    mass = robot.total_mass_kg
    centre = trunk_centre_body(robot, motion.plan)
    if centre is not None:  # the root's origin is not the trunk's centre: the mass is there
        if motion.plan.payload_kg > 0.0:  # moved towards the payload
            share = motion.plan.payload_kg / mass
            centre = centre + share * (np.asarray(motion.plan.payload_com_m) - centre)
        offset, extra = body_point_world(
            centre, motion.q[rows, 3:7], motion.v[rows, 3:6], motion.a[rows, 3:6]
        )
        body, acc = body + offset, acc + extra
    elif motion.plan.payload_kg > 0.0:  # the mass's centre moves towards the payload
        offset, extra = payload_offset_world(
            motion.plan, mass, motion.q[rows, 3:7], motion.v[rows, 3:6], motion.a[rows, 3:6]
        )
        body, acc = body + offset, acc + extra
    gravity = np.asarray(robot.gravity_world, dtype=float)
    wrench = np.zeros((len(body), 6))
    np.multiply(mass, acc - gravity, out=wrench[:, :3])
    if not (np.isfinite(wrench).all() and np.isfinite(body).all()):
        for name, values in (("position_world", body), ("acceleration_world", acc)):
            _check_finite_rows(values, f"motion.body.{name}", rows.start or 0)
    return body, wrench


def _check_finite_rows(values: np.ndarray, name: str, first_sample: int) -> None:
    """InputError naming the first sample of ``values`` (n, 3) that holds NaN or inf."""
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        sample = first_sample + int(np.argmax(bad))
        raise InputError(
            f"{name} contains NaN or inf (sample {sample}: {values[int(np.argmax(bad))]}); "
            "plan the motion with hexdyn.motion.plan_motion or give finite values"
        )


def _check_one_value_for_every_foot(options: ForceOptions) -> None:
    """ParameterError for per-contact options: the support feet change from sample to sample.

    Raises:
        ParameterError: ``mu``, ``f_min_N`` or ``f_max_N`` holds one value a contact.
    """
    for name in ("mu", "f_min_N", "f_max_N"):
        value = getattr(options, name)
        if isinstance(value, tuple):
            raise ParameterError(
                name,
                value,
                f"an analysis takes one {name} for every foot (its support feet change from "
                f"sample to sample), got {value}; give a single number",
            )


def _moments_about(rows: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Wrench rows ``[F; M_o]`` along the last axis (..., 6) as ``[F; M_o - c x F]``."""
    out = np.array(rows, dtype=float, copy=True)
    out[..., 3:] -= np.cross(centre, out[..., :3])
    return out


def distribute_over_motion(
    robot: Robot,
    motion: Motion,
    terms: DynamicsTerms,
    rows: slice,
    options: ForceOptions,
    *,
    groups: list[tuple[np.ndarray, np.ndarray]] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot forces for the samples ``rows`` of a motion.

    Samples are grouped by their number of support feet (:func:`~hexdyn.stability.support_sets`
    of the contact patterns); each number is one :func:`~hexdyn.contact.distribute_forces`
    call. ``groups`` is ``contact_groups(motion.contact[rows])`` when already computed.

    Returns:
        ``foot_forces`` (n, n_legs, 3) N world, ``status`` (n,) int codes of
        :data:`hexdyn.contact.STATUS_NAMES`, ``residual`` (n,) norm of the unbalanced wrench.

    Raises:
        InputError: the body's motion, the feet or the Jacobians hold NaN or inf.
    """
    contact = motion.contact[rows]
    n = contact.shape[0]
    forces = np.zeros((n, robot.n_legs, 3))
    status = np.zeros(n, dtype=np.int8)
    residual = np.zeros(n)
    # the friction cones stand on the ground plane (None: level, +z)
    normals = None if motion.ground.level else motion.ground.normal_world
    if options.model == "whole-body":
        wrench_all = terms.rnea[:, :6]
        jacobian_base = terms.foot_jacobian_columns(0, 6)  # (n, n_legs, 3, 6)
        centre = trunk_centre_body(robot, motion.plan)
        if centre is not None:
            # moments about the trunk's centre, not the root's origin: M_c = M_o - c x F
            wrench_all = _moments_about(wrench_all, centre)
            # each foot's base columns are the wrench rows its force makes: (n, n_legs, 3, 6)
            jacobian_base = _moments_about(jacobian_base, centre)
    else:
        reference, wrench_all = _paper_wrench(robot, motion, rows)
        feet = terms.foot_positions_world
    if groups is None:
        groups = contact_groups(contact)
    for sel, legs in support_sets(groups, n, robot.n_legs):
        if legs.shape[1] == 0:
            status[sel] = STATUS_NAMES.index("unbalanced")
            residual[sel] = np.linalg.norm(wrench_all[sel], axis=1)
            continue
        if options.model == "whole-body":
            # J_base^T of every support foot side by side: (s, 6, 3k)
            blocks = jacobian_base[sel[:, None], legs]  # (s, k, 3, 6)
            maps = np.moveaxis(blocks, -1, 1).reshape(len(sel), 6, 3 * legs.shape[1])
        else:
            maps = contact_map(feet[sel[:, None], legs], reference[sel])  # (s, 6, 3k)
        batch = distribute_forces(maps, wrench_all[sel], options, normals=normals)
        forces[sel[:, None], legs] = batch.forces_world
        status[sel] = batch.status
        residual[sel] = batch.residual_norm
    return forces, status, residual


def iter_analysis(
    robot: Robot | None = None,
    gait: str | GaitPattern | None = None,
    force_model: str = "qp",
    mu: float = 0.5,
    rate_hz: float = 100.0,
    cycles: int = 1,
    *,
    plan: GaitPlan | None = None,
    forces: ForceOptions | None = None,
    chunk_samples: int = CHUNK_SAMPLES,
    progress: Progress | None = None,
) -> Iterator[GaitAnalysis]:
    """The analysis of :func:`analyze`, one window of ``chunk_samples`` samples at a time.

    Each window is planned (``plan_motion(..., samples=window)``), then its dynamics, forces,
    torques and margins are computed, and it is yielded as a :class:`GaitAnalysis` of those
    samples only: memory is bounded by the window, whatever the run's length. The chunks'
    arrays, end to end, are :func:`analyze`'s (which is their concatenation); a chunk's
    ``info`` holds the continuity jumps of the phases it samples (the run's are their maxima).

    Args:
        robot: the robot; the paper's hexapod by default.
        gait: gait name or pattern, as :func:`analyze`.
        force_model: ``"paper"``, ``"qp"`` or ``"whole-body"``.
        mu: friction coefficient of the cones, > 0.
        rate_hz: sampling rate, Hz, > 0.
        cycles: number of gait cycles, >= 1.
        plan: walking options; ``hexdyn.stance.default_plan(robot)`` by default.
        forces: full force options; overrides ``force_model`` and ``mu`` when given.
        chunk_samples: samples per chunk, >= 1.
        progress: called with a short message as each chunk is planned and analyzed.

    Yields:
        One :class:`GaitAnalysis` per window, in time order.

    Raises:
        InputError, ParameterError, SolverError, GaitError: bad options, before any work.
        UnreachableTarget, JointLimitError: the gait asks a leg for what it cannot do.
    """
    from hexdyn.model.robot import load_robot

    robot = robot if robot is not None else load_robot()
    require_robot(robot, "analyze", floating_base=True)
    if plan is not None:  # a payload is added to a copy of the trunk's inertia
        robot = with_payload(robot, Payload.of_plan(plan))
    options = forces or ForceOptions(model=force_model, mu=mu)
    _check_one_value_for_every_foot(options)
    if not (isinstance(chunk_samples, (int, np.integer)) and chunk_samples >= 1):
        raise ParameterError(
            "chunk_samples", chunk_samples, f"chunk_samples must be >= 1, got {chunk_samples}"
        )
    pattern = resolve_gait(gait, robot.n_legs)
    n = run_samples(robot, plan, rate_hz=rate_hz, cycles=cycles)
    return _chunks(
        robot, pattern, options, rate_hz, cycles, plan, n, int(chunk_samples), progress
    )


def run_samples(
    robot: Robot, plan: GaitPlan | None, *, rate_hz: float, cycles: int
) -> int:
    """The number of samples of an analysis (``cycles`` cycles at ``rate_hz``), no array made.

    Raises:
        ParameterError: ``rate_hz`` is not finite and > 0 or ``cycles`` not a whole number >= 1.
    """
    if not (isinstance(cycles, (int, np.integer)) and cycles >= 1):
        raise ParameterError("cycles", cycles, f"cycles must be a whole number >= 1, got {cycles}")
    walk = plan if plan is not None else robot.derived("default_plan", lambda: default_plan(robot))
    return sample_count(cycles * walk.cycle_time_s, rate_hz, endpoint=False)


def _chunks(
    robot: Robot,
    pattern: GaitPattern,
    options: ForceOptions,
    rate_hz: float,
    cycles: int,
    plan: GaitPlan | None,
    n: int,
    chunk_samples: int,
    progress: Progress | None,
) -> Iterator[GaitAnalysis]:
    """The chunks of :func:`iter_analysis`, its options checked."""
    say = progress or (lambda message: None)
    clock = time.perf_counter()
    sway = balanced_sway(robot, pattern, plan, rate_hz) if options.model == "whole-body" else None
    for start in range(0, n, chunk_samples):
        rows = slice(start, min(start + chunk_samples, n))
        motion = plan_motion(
            robot, pattern, rate_hz=rate_hz, cycles=cycles, plan=plan, samples=rows,
            body_sway=sway,
        )
        yield _analyze_motion(robot, pattern, motion, options, rate_hz, cycles)
        say(
            f"planned and analyzed {rows.stop}/{n} samples of {pattern.name} "
            f"({time.perf_counter() - clock:.2f} s)"
        )


def balanced_sway(
    robot: Robot, pattern: GaitPattern, plan: GaitPlan | None, rate_hz: float
) -> DiagonalSway | None:
    """The whole-body sway of a run (:func:`~hexdyn.balance.whole_body_sway`), kept with it."""
    walk = plan if plan is not None else robot.derived("default_plan", lambda: default_plan(robot))
    key = f"whole_body_sway {pattern!r} {walk!r} {float(rate_hz)!r}"
    return robot.derived(key, lambda: whole_body_sway(robot, pattern, walk, rate_hz)[0])


def _status_labels(status: np.ndarray) -> np.ndarray:
    """(n,) str: the names of the status codes (n,) of :data:`STATUS_NAMES`.

    Of the width of the longest name among them (``"<U7"`` when every sample is optimal), as
    NumPy makes strings of Python's.
    """
    present = np.flatnonzero(np.bincount(status, minlength=len(STATUS_NAMES)))
    width = max((len(STATUS_NAMES[code]) for code in present), default=1)
    return np.array(STATUS_NAMES, dtype=f"<U{width}")[status]


def _analyze_motion(
    robot: Robot,
    pattern: GaitPattern,
    motion: Motion,
    options: ForceOptions,
    rate_hz: float,
    cycles: int,
) -> GaitAnalysis:
    """Dynamics, forces, torques and margins of a planned motion (one chunk), as a result."""
    everything = slice(0, len(motion.t))
    groups = contact_groups(motion.contact)
    terms = compute_dynamics_terms(robot, motion.q, motion.v, motion.a)
    foot_forces, status, residual = distribute_over_motion(
        robot, motion, terms, everything, options, groups=groups
    )
    tau, parts = torques_from_terms(robot, terms, foot_forces)
    # copies: the dynamics terms' arrays are views of one block that holds the Jacobians too
    feet, com = terms.foot_positions_world.copy(), terms.com_world.copy()
    # one set of support polygons for the static margin (the CoM) and the dynamic one (the ZMP)
    polygons = support_polygons(feet, motion.contact, groups=groups)
    margin = support_margins(com, feet, motion.contact, polygons=polygons)
    zmp_margin = dynamic_margins(
        motion.q, terms.rnea[:, :6], feet, motion.contact, polygons=polygons
    )
    return GaitAnalysis(
        robot=robot,
        gait=pattern.name,
        force_model=options.model,
        mu=None if options.model == "paper" or options.mu is None else float(options.mu),  # type: ignore[arg-type]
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
        tau_terms={key: np.array(parts[key]) for key in TERM_NAMES},
        joint_names=robot.joint_names,
        force_status=_status_labels(status),
        wrench_residual=residual,
        base_residual=parts.base_residual,
        stability_margin=margin,
        dynamic_margin=zmp_margin,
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
            **motion_info(motion),
        },
    )


#: The entries of ``info`` that are maxima over the run's phases.
_MAX_INFO = ("continuity_q_jump_rad", "continuity_v_jump_rad_s")


def concatenate_chunks(chunks: Iterable[GaitAnalysis]) -> GaitAnalysis:
    """One :class:`GaitAnalysis` from the consecutive chunks of :func:`iter_analysis`.

    The arrays are joined end to end; ``info``'s continuity jumps are the chunks' maxima.

    Raises:
        InputError: no chunk.
    """
    parts: dict[str, list[np.ndarray]] = {name: [] for name in SAMPLE_FIELDS}
    parts.update({f"tau_{key}": [] for key in TERM_NAMES})
    first: GaitAnalysis | None = None
    jumps = dict.fromkeys(_MAX_INFO, 0.0)
    for chunk in chunks:
        first = first or chunk
        for name in SAMPLE_FIELDS:
            parts[name].append(getattr(chunk, name))
        for key in TERM_NAMES:
            parts[f"tau_{key}"].append(chunk.tau_terms[key])
        for key in _MAX_INFO:
            jumps[key] = max(jumps[key], chunk.info[key])
    if first is None:
        raise InputError("no chunk to concatenate: iter_analysis yields at least one")
    # each array joined, then its chunks dropped: the peak is the run's arrays and one field
    joined: dict[str, Any] = {name: np.concatenate(parts.pop(name)) for name in list(parts)}
    return dataclasses.replace(
        first,
        **{name: joined.pop(name) for name in SAMPLE_FIELDS},
        tau_terms={key: joined.pop(f"tau_{key}") for key in TERM_NAMES},
        info={**first.info, **jumps},
    )


def analyze(
    robot: Robot | None = None,
    gait: str | GaitPattern | None = None,
    force_model: str = "qp",
    mu: float = 0.5,
    rate_hz: float = 100.0,
    cycles: int = 1,
    *,
    plan: GaitPlan | None = None,
    forces: ForceOptions | None = None,
    chunk_size: int = CHUNK_SAMPLES,
    progress: Progress | None = None,
) -> GaitAnalysis:
    """Joint angles, foot forces and joint torques of a robot over a gait.

    The chunks of :func:`iter_analysis` joined end to end (:func:`concatenate_chunks`): the
    result holds the whole run; stream a long run with :func:`iter_analysis` instead.

    Args:
        robot: the robot; the paper's hexapod by default.
        gait: gait name (``"tripod"``, ``"tetrapod"``, ``"ripple"``, ``"wave"``; ``"trot"``,
            ``"pace"``, ``"crawl"`` for four legs) or a :class:`hexdyn.gait.GaitPattern`; None
            for the default of the number of legs (tripod for six, trot for four).
        force_model: ``"paper"``, ``"qp"`` or ``"whole-body"``.
        mu: friction coefficient of the cones, > 0 (``"qp"``, ``"whole-body"``).
        rate_hz: sampling rate, Hz, > 0.
        cycles: number of gait cycles.
        plan: walking options (cycle time, stroke, body height, profiles, swing);
            ``hexdyn.stance.default_plan(robot)`` by default (the paper's for its hexapod).
        forces: full force options; overrides ``force_model`` and ``mu`` when given.
        chunk_size: samples per chunk of planning, dynamics and forces (bounds their
            temporaries).
        progress: called with a short message as each stage and chunk finishes.

    Returns:
        The :class:`~hexdyn.result.GaitAnalysis`.

    Raises:
        InputError, ParameterError, SolverError, GaitError: bad options, before any work.
        UnreachableTarget, JointLimitError: the gait asks a leg for what it cannot do.
    """
    if not (isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1):
        raise ParameterError("chunk_size", chunk_size, f"chunk_size must be >= 1, got {chunk_size}")
    clock = time.perf_counter()
    chunks = iter_analysis(
        robot, gait, force_model, mu, rate_hz, cycles, plan=plan, forces=forces,
        chunk_samples=chunk_size, progress=progress,
    )
    notes = RunNotes()
    result = concatenate_chunks(notes.watch(chunks))
    if progress is not None:
        for line in notes.lines():
            progress(line)
        progress(f"done in {time.perf_counter() - clock:.2f} s")
    return result


class RunNotes:
    """What the progress messages say of a run's samples whose forces or balance fail.

    Gathered chunk by chunk (:meth:`watch`), so a streamed run says the same as a whole one:
    per status of :data:`STATUS_NAMES` other than ``"optimal"`` the count and first and last
    times; the statically unstable samples' count, times and lowest margin; the samples whose
    whole-robot ZMP leaves the support polygon (the dynamic margin, :mod:`hexdyn.zmp`). Each
    line says which balance it means: the force model's wrench (the status), the centre of mass
    over the polygon (static), or the whole robot's ZMP (dynamic).
    """

    def __init__(self) -> None:
        self.n = 0
        # per status and for the unstable samples: count, first and last time, s
        self._seen: dict[str, list[float]] = {}
        self._lowest_margin = np.inf
        self._lowest_dynamic = np.inf
        self._on_two_feet = 0
        self._model = ""

    def _note(self, key: str, times: np.ndarray) -> None:
        if times.size:
            seen = self._seen.setdefault(key, [0, float(times[0]), 0.0])
            seen[0] += times.size
            seen[2] = float(times[-1])

    def add(self, chunk: GaitAnalysis) -> None:
        """Fold the next chunk in (chunks in time order)."""
        self.n += chunk.n_samples
        self._model = chunk.force_model
        for name in STATUS_NAMES[1:]:
            self._note(name, chunk.t[chunk.force_status == name])
        unstable = chunk.stability_margin < 0.0
        self._note("unstable", chunk.t[unstable])
        if unstable.any():
            self._lowest_margin = min(self._lowest_margin, float(chunk.stability_margin.min()))
            self._on_two_feet += int(np.sum(unstable & (chunk.contact.sum(axis=1) == 2)))
        dynamic = chunk.dynamic_margin
        self._note("off_support", chunk.t[dynamic < -ZMP_TOLERANCE_M])
        finite = dynamic[~np.isnan(dynamic)]
        if finite.size:
            self._lowest_dynamic = min(self._lowest_dynamic, float(finite.min()))

    def watch(self, chunks: Iterable[GaitAnalysis]) -> Iterator[GaitAnalysis]:
        """The chunks, each folded in as it passes."""
        for chunk in chunks:
            self.add(chunk)
            yield chunk

    def lines(self) -> list[str]:
        """The messages, one a line."""
        lines = []
        for name, what in zip(STATUS_NAMES[1:], _STATUS_NOTES[1:], strict=True):
            if name in self._seen:
                count, first, last = self._seen[name]
                lines.append(
                    f"{int(count)} of {self.n} samples {what} ({self._model} model's wrench; "
                    f"t = {first:.3f} .. {last:.3f} s)"
                )
        if "unstable" in self._seen:
            count, first, last = self._seen["unstable"]
            two = (
                f"; {self._on_two_feet} of them on two feet, where the static margin is never "
                "positive"
                if self._on_two_feet
                else ""
            )
            lines.append(
                f"statically unstable at {int(count)} of {self.n} samples: the centre of mass "
                f"leaves the support polygon (t = {first:.3f} .. {last:.3f} s, margin down "
                f"to {self._lowest_margin:.4f} m){two}; the force status judges the "
                f"{self._model} model's wrench, the dynamic margin the whole robot's ZMP"
            )
        if "off_support" in self._seen:
            count, first, last = self._seen["off_support"]
            lines.append(
                f"dynamically unbalanced at {int(count)} of {self.n} samples: the whole robot's "
                f"ZMP leaves the support polygon (t = {first:.3f} .. {last:.3f} s, dynamic "
                f"margin down to {self._lowest_dynamic:.4f} m)"
            )
        elif "unstable" in self._seen and np.isfinite(self._lowest_dynamic):
            lines.append(
                f"dynamically balanced at every sample: the whole robot's ZMP stays on the "
                f"support polygon (dynamic margin down to {self._lowest_dynamic:.2g} m)"
            )
        return lines
