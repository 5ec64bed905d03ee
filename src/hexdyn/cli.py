"""The ``hexdyn`` command line.

Every command takes ``--urdf FILE`` and ``--help``. A bad argument or input ends a command with
a one-line message and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from hexdyn.errors import HexdynError

EXIT_USAGE = 2


def _add_robot_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--urdf", type=Path, default=None, help="robot URDF (default: the paper's hexapod)"
    )


def _cmd_urdf(args: argparse.Namespace) -> int:
    from hexdyn.model.params import parse_assignment, render_urdf, write_urdf

    overrides = dict(parse_assignment(item) for item in args.set or [])
    text = render_urdf(overrides, xacro_path=args.xacro)
    if args.output is None:
        sys.stdout.write(text)
    else:
        path = write_urdf(text, args.output)
        print(f"wrote {path}", file=sys.stderr)
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from hexdyn.kinematics import dh_leg
    from hexdyn.model import load_robot

    robot = load_robot(args.urdf)
    print(robot.summary())
    print("\nleg inverse kinematics (knee up), foot target in the leg frame:")
    for leg in robot.legs:
        kin = dh_leg(robot, leg)
        if kin is None or not kin.closed_form:
            print(f"  leg {leg.number} {leg.name}: not a 3R DH leg (numeric IK)")
            continue
        side = 1.0 if leg.side != "right" else -1.0
        target = np.array([0.0, side * args.reach, -args.depth])
        q = kin.ik(target)
        back = kin.fk(q)
        angles = ", ".join(f"{a:+8.3f}" for a in np.degrees(q))
        print(
            f"  leg {leg.number} {leg.name:<13} target ({target[0]:+.3f}, {target[1]:+.3f}, "
            f"{target[2]:+.3f}) m -> theta = ({angles}) deg, FK error "
            f"{np.linalg.norm(back - target):.1e} m"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hexdyn`` command."""
    parser = argparse.ArgumentParser(
        prog="hexdyn",
        description="Kinematics, foot forces and joint torques of walking robots over a gait.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    info = sub.add_parser("info", help="summarize a robot and solve each leg's IK once")
    _add_robot_options(info)
    info.add_argument("--reach", type=float, default=0.193, help="lateral foot offset, m")
    info.add_argument("--depth", type=float, default=0.14, help="foot depth below the hip, m")
    info.set_defaults(func=_cmd_info)

    urdf = sub.add_parser("urdf", help="render the parametric hexapod's xacro to URDF")
    urdf.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override a parameter (SI units, radians), e.g. --set tibia_length=0.12",
    )
    urdf.add_argument(
        "-o", "--output", type=Path, default=None, help="output file (default: stdout)"
    )
    urdf.add_argument(
        "--xacro", type=Path, default=None, help="xacro source (default: the hexapod)"
    )
    urdf.set_defaults(func=_cmd_urdf)

    for register in _EXTRA_COMMANDS:
        register(sub, _add_robot_options)
    return parser


#: Commands contributed by other modules: ``register(subparsers, add_robot_options)``.
_EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction, Callable], None]] = []


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``hexdyn`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HexdynError as exc:
        message = str(exc).strip().replace("\n", " ")
        print(f"hexdyn {args.command}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"hexdyn {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and closed early
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
