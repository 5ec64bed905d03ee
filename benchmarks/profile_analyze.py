"""Profile ``hexdyn.analyze``: ``python benchmarks/profile_analyze.py [--rate HZ] [--model M]``.

Runs the analysis a few times to warm up, then ``--repeat`` times under pyinstrument when it is
installed (``pip install pyinstrument``; a call tree), else under cProfile (the functions with
the largest cumulative time).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

import hexdyn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=100.0, help="sampling rate, Hz (100)")
    parser.add_argument("--model", default="qp", help="force model (qp)")
    parser.add_argument("--gait", default="tripod", help="gait (tripod)")
    parser.add_argument("--repeat", type=int, default=50, help="profiled runs (50)")
    args = parser.parse_args()
    robot = hexdyn.load_robot()

    def run() -> None:
        hexdyn.analyze(robot, args.gait, force_model=args.model, rate_hz=args.rate)

    for _ in range(3):
        run()
    try:
        from pyinstrument import Profiler
    except ImportError:
        profile = cProfile.Profile()
        profile.enable()
        for _ in range(args.repeat):
            run()
        profile.disable()
        pstats.Stats(profile).sort_stats("cumulative").print_stats(40)
        return
    profiler = Profiler(interval=0.0002)
    profiler.start()
    for _ in range(args.repeat):
        run()
    profiler.stop()
    print(profiler.output_text(unicode=False, color=False))


if __name__ == "__main__":
    main()
