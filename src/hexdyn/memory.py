"""How much memory an analysis needs, and how much the machine can give it.

:func:`analysis_bytes` estimates the peak of :func:`hexdyn.analyze` and writing its result
(planning, dynamics, forces, torques, summary, CSV, JSON, NPZ and figures) from the sizes of
the arrays the pipeline keeps per sample; :func:`streamed_analysis_bytes` that of
``hexdyn analyze``, which plans, analyzes and writes one chunk at a time
(:func:`hexdyn.analysis.iter_analysis`, :func:`hexdyn.report.stream.write_streamed`).
:func:`available_bytes` reads what the process may still allocate (``MemAvailable`` of
``/proc/meminfo``, the address-space and data rlimits, the cgroup's ``memory.max``,
whichever is lowest); :func:`check_analysis_fits` refuses a run that does not fit, before
any work, with the estimate and the options that lower it.
"""

from __future__ import annotations

import resource
from pathlib import Path

from hexdyn.errors import ParameterError
from hexdyn.model.robot import Robot

#: Bytes of a float64.
_F8 = 8
#: Peak over the arrays kept per sample, for a run analyzed whole (:func:`hexdyn.analyze`,
#: planned by windows, then written). Measured with tracemalloc on the hexapod (50 Hz, 600 and
#: 2,400 samples): 1.74 KB per sample over the 2.0 KB :func:`kept_bytes_per_sample` counts
#: (the result keeps no foot targets or body path), 0.87 times (tests/test_output_unit.py
#: checks the estimate against it).
PEAK_OVER_KEPT = 0.9
#: Peak of one chunk's planning, dynamics and forces over the arrays kept per sample: a bound
#: (the planner's temporaries; a whole run planned at once measured 1.5 times).
CHUNK_PEAK_OVER_KEPT = 2.0
#: Memory a run needs whatever its length (interpreter, Pinocchio, compiled kernels, one chunk
#: of the dynamics stage, the figures), bytes.
FIXED_BYTES = 400 * 2**20
#: Share of the available memory a run may plan to use.
USABLE_FRACTION = 0.9


def kept_bytes_per_sample(robot: Robot) -> int:
    """Bytes per sample of the arrays an analysis keeps until it is written.

    The motion (t, q, v, a, contacts, foot targets, the body's path and phase starts), the
    results (foot positions and forces, centre of mass, torques and their four parts, base
    residual, status and its labels, residual, margin).
    """
    nq, nv = robot.model.nq, robot.model.nv
    legs, joints = robot.n_legs, len(robot.joint_names)
    motion = _F8 * (1 + nq + 2 * nv + 3 * legs + 9 + legs) + legs
    results = _F8 * (3 * legs + 3 + 3 * legs + 5 * joints + 6 + 1 + 1) + 1 + 4 * 12
    return int(motion + results)


def analysis_bytes(robot: Robot, n_samples: int) -> int:
    """Estimated peak memory of analyzing and writing ``n_samples`` samples, bytes."""
    return int(FIXED_BYTES + PEAK_OVER_KEPT * kept_bytes_per_sample(robot) * n_samples)


#: Bytes a streamed run's peak grows by per sample of the run, at most: the times of the
#: samples whose forces are not optimal and of those statically unstable, listed in the
#: summary (a Python float in a list, 32 bytes, each), and the archive's bookkeeping. Measured
#: with tracemalloc on the hexapod, all samples optimal: 67 bytes a sample between 480 and
#: 1,920 samples (chunks of 60, tests/test_streamed_output.py), 37 between 9,600 and 28,800
#: (chunks of 300).
STREAMED_BYTES_PER_SAMPLE = 128


def streamed_analysis_bytes(
    robot: Robot, n_samples: int, *, chunk_samples: int, figure_samples: int
) -> int:
    """Estimated peak memory of ``hexdyn analyze``, which streams its run chunk by chunk, bytes.

    One chunk's planning, dynamics and forces (``chunk_samples``), the samples kept for the
    figures (``figure_samples``, the first two cycles, 0 without figures), the copy buffers of
    the archive, and :data:`STREAMED_BYTES_PER_SAMPLE` of the run.
    """
    kept = kept_bytes_per_sample(robot)
    chunk = CHUNK_PEAK_OVER_KEPT * kept * min(chunk_samples, n_samples)
    return int(
        FIXED_BYTES + chunk + kept * figure_samples + STREAMED_BYTES_PER_SAMPLE * n_samples
    )


def meminfo_available_bytes() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo``, bytes; None where it cannot be read."""
    try:
        text = Path("/proc/meminfo").read_text(encoding="ascii")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return None


def status_bytes(field: str) -> int | None:
    """A ``kB`` field of ``/proc/self/status`` (VmSize, VmData), bytes."""
    try:
        text = Path("/proc/self/status").read_text(encoding="ascii")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    return None


def cgroup_available_bytes() -> int | None:
    """The cgroup's ``memory.max`` less its ``memory.current``, bytes; None without a limit."""
    root = Path("/sys/fs/cgroup")
    try:
        limit = (root / "memory.max").read_text(encoding="ascii").strip()
        if limit == "max":
            return None
        current = int((root / "memory.current").read_text(encoding="ascii").strip())
    except (OSError, ValueError):
        return None
    return max(int(limit) - current, 0)


def available_bytes() -> tuple[int | None, str]:
    """What this process may still allocate, bytes, and where the bound comes from.

    Returns:
        ``(bytes, source)``: the lowest of ``MemAvailable`` (``/proc/meminfo``), the soft
        ``RLIMIT_AS`` less the address space in use, the soft ``RLIMIT_DATA`` less the data
        in use and the cgroup's ``memory.max`` less its ``memory.current``; ``(None, "")``
        when none is known.
    """
    bounds: list[tuple[int, str]] = []
    meminfo = meminfo_available_bytes()
    if meminfo is not None:
        bounds.append((meminfo, "MemAvailable in /proc/meminfo"))
    for limit_name, field, flag in (
        ("RLIMIT_AS", "VmSize", "ulimit -v"),
        ("RLIMIT_DATA", "VmData", "ulimit -d"),
    ):
        soft = resource.getrlimit(getattr(resource, limit_name))[0]
        if soft != resource.RLIM_INFINITY:
            used = status_bytes(field) or 0
            bounds.append((max(soft - used, 0), f"the {limit_name} limit ({flag})"))
    cgroup = cgroup_available_bytes()
    if cgroup is not None:
        bounds.append((cgroup, "the cgroup's memory.max"))
    if not bounds:
        return None, ""
    return min(bounds)


def _size(n: float) -> str:
    for unit, scale in (("GB", 2**30), ("MB", 2**20)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n / 1024:.0f} KB" if n >= 1024 else f"{n:.0f} B"


def check_analysis_fits(
    robot: Robot,
    n_samples: int,
    *,
    rate_hz: float,
    cycles: int,
    chunk_samples: int | None = None,
    figure_samples: int = 0,
) -> int:
    """Refuse an analysis the machine's memory cannot hold, before any work.

    Args:
        robot: the robot analyzed.
        n_samples: samples of the run (rate x cycles x cycle time).
        rate_hz: the sampling rate, Hz, for the message.
        cycles: gait cycles, for the message.
        chunk_samples: samples a chunk when the run is streamed
            (:func:`streamed_analysis_bytes`); None for a run analyzed whole
            (:func:`analysis_bytes`).
        figure_samples: samples kept for the figures of a streamed run.

    Returns:
        The estimate, bytes.

    Raises:
        ParameterError: the estimate exceeds :data:`USABLE_FRACTION` of
            :func:`available_bytes`; the message gives both and the options that lower the
            need.
    """
    if chunk_samples is None:
        need = analysis_bytes(robot, n_samples)
    else:
        need = streamed_analysis_bytes(
            robot, n_samples, chunk_samples=chunk_samples, figure_samples=figure_samples
        )
    have, source = available_bytes()
    if have is None or need <= USABLE_FRACTION * have:
        return need
    per_sample = (need - FIXED_BYTES) / max(n_samples, 1)
    fits = max(int((USABLE_FRACTION * have - FIXED_BYTES) / per_sample), 0)
    cut = n_samples / max(fits, 1)
    flags = f"--rate {rate_hz / cut:.3g} or --cycles {max(int(cycles / cut), 1)}"
    raise ParameterError(
        "rate_hz",
        rate_hz,
        f"{n_samples:,} samples ({rate_hz:g} Hz, {cycles} cycle(s)) need about {_size(need)} "
        f"({_size(per_sample)} per sample) but {_size(have)} is available ({source}); about "
        f"{fits:,} samples fit: lower the rate or the cycles, e.g. {flags}"
    )
