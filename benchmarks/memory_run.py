"""Peak memory of one long analysis, in a fresh process: ``python benchmarks/memory_run.py``.

Runs ``hexdyn.analyze`` (tripod, qp) over ``--samples`` samples (600,000 by default: one cycle at
100 kHz) and prints one JSON line: the samples, the run time, the peak of the memory traced by
``tracemalloc`` during the run (NumPy's arrays included), the process's peak resident size
before and after (``resource.getrusage``), and the size of the result's arrays, each also per
sample. ``bench_memory.py`` runs it; it can be run by hand as well.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
import tracemalloc

import hexdyn


def _rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=600_000, help="samples (one cycle)")
    args = parser.parse_args()
    robot = hexdyn.load_robot()
    hexdyn.analyze(robot, "tripod", force_model="qp")  # imports and first calls out of the way
    rate_hz = args.samples / 6.0  # the paper's 6 s cycle
    rss_before = _rss_bytes()
    tracemalloc.start()
    start = time.perf_counter()
    result = hexdyn.analyze(robot, "tripod", force_model="qp", rate_hz=rate_hz)
    elapsed = time.perf_counter() - start
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_after = _rss_bytes()
    arrays = [value for value in vars(result).values() if hasattr(value, "nbytes")]
    arrays += list(result.tau_terms.values())
    result_bytes = sum(int(array.nbytes) for array in arrays)
    n = result.n_samples
    print(
        json.dumps(
            {
                "samples": n,
                "seconds": elapsed,
                "traced_peak_bytes": traced_peak,
                "traced_peak_bytes_per_sample": traced_peak / n,
                "rss_peak_before_bytes": rss_before,
                "rss_peak_after_bytes": rss_after,
                "rss_growth_bytes_per_sample": (rss_after - rss_before) / n,
                "result_bytes_per_sample": result_bytes / n,
            }
        )
    )


if __name__ == "__main__":
    main()
