"""One design of a sweep: its variant, its gait analysis and its row of results.

:func:`evaluate` is what a worker runs: a pure function of the design and the sweep's
settings, so the same design gives the same row, to the last bit, on any backend. Whatever goes
wrong with the design (an unreachable foot, a parameter out of range) becomes the row's
``status``; only a dying worker loses a row, and the backends retry it (:mod:`.backends`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexdyn.sweep.space import CATEGORICAL, PLAN_FIELDS, SWING_FIELDS

#: The status of a design analysed without error.
OK = "ok"


@dataclass(frozen=True)
class Settings:
    """What every design of a sweep shares.

    Attributes:
        design: the shipped design whose xacro arguments are swept (``"hexapod"``).
        rate_hz: sampling rate of each analysis, Hz.
        mu: friction coefficient of the cones.
        safety_factor: the sizing's factor on torque.
        sizing: suggest actuators, energy and cost of transport for each design.
    """

    design: str = "hexapod"
    rate_hz: float = 50.0
    mu: float = 0.5
    safety_factor: float = 1.5
    sizing: bool = True


def group_columns(groups: list[str]) -> list[str]:
    """The per-group columns of a row, for joint groups ``groups`` (``coxa``, ...)."""
    keys = [_key(g) for g in groups]
    return (
        [f"peak_torque_{k}_Nm" for k in keys]
        + [f"rms_torque_{k}_Nm" for k in keys]
    )


def _key(group: str) -> str:
    return group.replace(" ", "_")


def result_columns(groups: list[str]) -> dict[str, str]:
    """``{column: kind}`` of what a design's row measures, in order (docs/sweeps.md).

    Kinds: ``"float"``, ``"int"`` (-1 when not measured) and ``"str"``.
    """
    columns = {"status": "str", "attempts": "int", "mass_kg": "float",
               "peak_torque_Nm": "float", "rms_torque_Nm": "float"}
    columns.update({name: "float" for name in group_columns(groups)})
    columns.update({"peak_foot_force_N": "float", "min_stability_margin_m": "float",
                    "infeasible_samples": "int", "n_samples": "int"})
    columns.update({f"actuator_{_key(g)}": "str" for g in groups})
    columns.update({"actuator_mass_kg": "float", "energy_J": "float",
                    "cost_of_transport": "float", "sizing_status": "str"})
    return columns


def failed_row(status: str, groups: list[str], attempts: int = 1) -> dict[str, Any]:
    """The row of a design without results: NaN measures, -1 counts, empty names."""
    fill = {"float": float("nan"), "int": -1, "str": ""}
    row = {name: fill[kind] for name, kind in result_columns(groups).items()}
    row.update(status=status, attempts=attempts)
    return row


def error_status(exc: BaseException) -> str:
    """``ErrorClass: message`` on one line."""
    message = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


def split_design(design: Mapping[str, Any]) -> tuple[dict[str, float], dict[str, float],
                                                     dict[str, float], dict[str, str]]:
    """A design's values: xacro arguments, plan fields, swing fields, gait and force model."""
    plan = {k: float(v) for k, v in design.items() if k in PLAN_FIELDS}
    swing = {k: float(v) for k, v in design.items() if k in SWING_FIELDS}
    names = {k: str(v) for k, v in design.items() if k in CATEGORICAL}
    xacro = {
        k: float(v) for k, v in design.items()
        if k not in PLAN_FIELDS and k not in SWING_FIELDS and k not in CATEGORICAL
    }
    return xacro, plan, swing, names


def retimed_peak_speed(
    peak_mps: float | None, cycle_s: float, stroke_m: float, new_cycle_s: float,
    new_stroke_m: float,
) -> float | None:
    """A plan's peak speed for another cycle time and stroke, the profile's shape kept.

    The body's mean speed is ``stroke / (duty factor cycle)``; a rest-to-rest profile's ramps
    take ``1 - mean phase speed / peak`` of each phase, so scaling the peak with
    ``(new_stroke / stroke) (cycle / new_cycle)`` keeps that share for every gait. None (the
    profile's default ramp) stays None; an unchanged cycle and stroke keep the peak as it is.
    """
    if peak_mps is None or (new_cycle_s == cycle_s and new_stroke_m == stroke_m):
        return peak_mps
    if not all(math.isfinite(v) and v > 0 for v in (new_cycle_s, new_stroke_m)):
        return peak_mps  # the plan refuses the bad cycle or stroke by its own name
    return peak_mps * (new_stroke_m / stroke_m) * (cycle_s / new_cycle_s)


def design_robot_and_plan(design: Mapping[str, Any], settings: Settings) -> tuple[Any, Any]:
    """The variant robot and its gait plan (the robot's default plan with the design's fields).

    A design that sets ``cycle_time_s`` or ``stroke_m`` and not ``peak_speed_mps`` gets the
    default plan's peak speed scaled with the mean speed (``stroke / cycle``): the body's
    profile keeps its shape (the ramps' share of each phase), so the paper's 0.056 m/s, which
    belongs to its 6 s cycle and 0.14 m stroke, is never kept for a cycle or stroke it cannot
    cover (:func:`retimed_peak_speed`).

    Raises:
        ParameterError: a design value out of range.
    """
    from hexdyn.stance import default_plan
    from hexdyn.sweep.variant import variant_robot

    xacro, plan_fields, swing_fields, _ = split_design(design)
    robot = variant_robot(xacro, settings.design)
    plan = default_plan(robot)
    changes: dict[str, Any] = dict(plan_fields)
    if "peak_speed_mps" not in changes:
        changes["peak_speed_mps"] = retimed_peak_speed(
            plan.peak_speed_mps, plan.cycle_time_s, plan.stroke_m,
            changes.get("cycle_time_s", plan.cycle_time_s), changes.get("stroke_m", plan.stroke_m),
        )
    if swing_fields:
        swing_changes: dict[str, Any] = dict(swing_fields)
        changes["swing"] = dataclasses.replace(plan.swing, **swing_changes)
    if changes:
        plan = dataclasses.replace(plan, **changes)
    return robot, plan


def evaluate(design: Mapping[str, Any], settings: Settings) -> dict[str, Any]:
    """The row of one design (without its parameters): status and measures.

    Args:
        design: ``{parameter: value}``, with ``gait`` and ``force_model``.
        settings: the sweep's :class:`Settings`.

    Returns:
        ``{column: value}`` of :func:`result_columns`.
    """
    from hexdyn.analysis import ForceOptions, analyze
    from hexdyn.sizing import joint_groups
    from hexdyn.sweep.variant import template_robot

    groups = list(joint_groups(template_robot(settings.design)))
    try:
        robot, plan = design_robot_and_plan(design, settings)
        options = ForceOptions(model=str(design["force_model"]), mu=settings.mu)
        result = analyze(
            robot, str(design["gait"]), rate_hz=settings.rate_hz, forces=options, plan=plan
        )
    except Exception as exc:  # any failure of the design is its row, never the sweep's
        return failed_row(error_status(exc), groups)
    return measure(result, settings)


def measure(result: Any, settings: Settings) -> dict[str, Any]:
    """The measures of a row from a design's :class:`~hexdyn.GaitAnalysis`."""
    from hexdyn.sizing import joint_groups

    by_group = joint_groups(result.robot)
    tau = np.asarray(result.tau)
    peak = np.max(np.abs(tau), axis=0)
    rms = np.sqrt(np.mean(tau**2, axis=0))
    index = {name: j for j, name in enumerate(result.joint_names)}
    row: dict[str, Any] = {
        "status": OK,
        "attempts": 1,
        "mass_kg": float(result.robot.total_mass_kg),
        "peak_torque_Nm": float(peak.max()),
        "rms_torque_Nm": float(rms.max()),
    }
    for group, joints in by_group.items():
        cols = [index[j] for j in joints]
        row[f"peak_torque_{_key(group)}_Nm"] = float(peak[cols].max())
    for group, joints in by_group.items():
        cols = [index[j] for j in joints]
        row[f"rms_torque_{_key(group)}_Nm"] = float(rms[cols].max())
    row["peak_foot_force_N"] = float(np.max(result.peak_foot_forces()))
    row["min_stability_margin_m"] = float(np.min(result.stability_margin))
    row["infeasible_samples"] = int(np.count_nonzero(result.force_status != "optimal"))
    row["n_samples"] = int(result.n_samples)
    row.update(_sizing(result, by_group, settings))
    return row


def _sizing(result: Any, by_group: Mapping[str, list[str]], settings: Settings) -> dict[str, Any]:
    """The lightest passing actuators per group, their mass, the energy and cost of transport."""
    from hexdyn.sizing import suggest

    empty: dict[str, Any] = {f"actuator_{_key(g)}": "" for g in by_group}
    empty.update(actuator_mass_kg=float("nan"), energy_J=float("nan"),
                 cost_of_transport=float("nan"))
    if not settings.sizing:
        return {**empty, "sizing_status": "not asked"}
    try:
        report = suggest(result, safety_factor=settings.safety_factor, rated_alternatives=False)
    except Exception as exc:  # no actuator passes: the design's row says so
        return {**empty, "sizing_status": error_status(exc)}
    out: dict[str, Any] = {
        f"actuator_{_key(g)}": report.actuators[joints[0]].name for g, joints in by_group.items()
    }
    cot = report.cost_of_transport
    out.update(
        actuator_mass_kg=float(sum(report.actuators[j].mass_kg for j in result.joint_names)),
        energy_J=float(report.electrical_energy_J),
        cost_of_transport=float("nan") if cot is None else float(cot),
        sizing_status=OK,
    )
    return out


def run_design(payload: tuple[Mapping[str, Any], Settings]) -> dict[str, Any]:
    """:func:`evaluate` of ``(design, settings)``: the task a sweep's workers run."""
    design, settings = payload
    return evaluate(design, settings)
