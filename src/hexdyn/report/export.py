"""Export a :class:`~hexdyn.result.GaitAnalysis` as CSV (time series), JSON (summary), NPZ."""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from hexdyn.result import TERM_KEYS, GaitAnalysis


@contextmanager
def _atomic(path: Path, mode: str = "w") -> Iterator[IO]:
    """Write to a temporary file beside ``path`` and rename it over ``path`` when done."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as handle:
            yield handle
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def time_series_columns(analysis: GaitAnalysis) -> tuple[list[str], np.ndarray]:
    """Column names (with units) and the (N, n_columns) table of the CSV export."""
    names: list[str] = ["t_s"]
    cols: list[np.ndarray] = [analysis.t]
    for k, axis in enumerate("xyz"):
        names.append(f"base_{axis}_m")
        cols.append(analysis.q[:, k])
    for k, axis in enumerate("xyz"):
        names.append(f"com_{axis}_m")
        cols.append(analysis.com[:, k])
    idx_q = analysis.robot.idx_q_joints
    idx_v = analysis.robot.idx_v_joints
    for j, joint in enumerate(analysis.joint_names):
        names += [f"{joint}_q_rad", f"{joint}_v_rad_s", f"{joint}_a_rad_s2"]
        cols += [analysis.q[:, idx_q[j]], analysis.v[:, idx_v[j]], analysis.a[:, idx_v[j]]]
    for i, leg in enumerate(analysis.robot.legs):
        names.append(f"leg{leg.number}_contact")
        cols.append(analysis.contact[:, i].astype(float))
        for k, axis in enumerate("xyz"):
            names.append(f"leg{leg.number}_foot_{axis}_m")
            cols.append(analysis.foot_positions[:, i, k])
        for k, axis in enumerate("xyz"):
            names.append(f"leg{leg.number}_force_{axis}_N")
            cols.append(analysis.foot_forces[:, i, k])
    for j, joint in enumerate(analysis.joint_names):
        names.append(f"{joint}_tau_Nm")
        cols.append(analysis.tau[:, j])
        for key in TERM_KEYS:
            names.append(f"{joint}_tau_{key}_Nm")
            cols.append(analysis.tau_terms[key][:, j])
    names += ["wrench_residual", "stability_margin_m"]
    cols += [analysis.wrench_residual, analysis.stability_margin]
    return names, np.column_stack(cols)


def write_csv(analysis: GaitAnalysis, path: str | Path) -> Path:
    """Write the time series, one row per sample, with a ``force_status`` column. Returns path."""
    target = Path(path)
    names, table = time_series_columns(analysis)
    with _atomic(target) as handle:
        writer = csv.writer(handle)
        writer.writerow([*names, "force_status"])
        for row, status in zip(table, analysis.force_status, strict=True):
            writer.writerow([*(f"{x:.10g}" for x in row), status])
    return target


def write_json(analysis: GaitAnalysis, path: str | Path) -> Path:
    """Write :meth:`GaitAnalysis.summary` as JSON. Returns the path."""
    target = Path(path)
    with _atomic(target) as handle:
        json.dump(analysis.summary(), handle, indent=2, allow_nan=False, default=_default)
        handle.write("\n")
    return target


def write_npz(analysis: GaitAnalysis, path: str | Path) -> Path:
    """Write every array of the analysis (compressed NPZ). Returns the path."""
    target = Path(path)
    arrays: dict[str, Any] = {
        "t": analysis.t,
        "q": analysis.q,
        "v": analysis.v,
        "a": analysis.a,
        "contact": analysis.contact,
        "foot_positions": analysis.foot_positions,
        "com": analysis.com,
        "foot_forces": analysis.foot_forces,
        "tau": analysis.tau,
        "joint_names": np.array(analysis.joint_names),
        "force_status": analysis.force_status.astype(str),
        "wrench_residual": analysis.wrench_residual,
        "base_residual": analysis.base_residual,
        "stability_margin": analysis.stability_margin,
    }
    for key in TERM_KEYS:
        arrays[f"tau_{key}"] = analysis.tau_terms[key]
    with _atomic(target, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return target


def _default(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    raise TypeError(f"cannot write {type(value).__name__} as JSON")
