"""The ``handsim`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from handsim.errors import HandsimError
from ik import IKError

__all__ = ["main"]

DEFAULT_MODEL = "models/finger/scene.xml"


def _curve(args: argparse.Namespace) -> int:
    from handsim.curves import paper_curve
    from ik import Finger, solve_exact

    finger = Finger.from_mjcf(args.model, args.finger)
    points = paper_curve(args.points)
    res = solve_exact(finger, points)
    print(f"{'x [m]':>8} {'y [m]':>8} {'θ1 [rad]':>9} {'θ2 [rad]':>9} {'θ3 [rad]':>9} {'error [m]':>10}")
    for p, t, e in zip(points, res.theta, res.error):
        print(f"{p[0]:8.4f} {p[1]:8.4f} {t[0]:9.4f} {t[1]:9.4f} {t[2]:9.4f} {e:10.2e}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="handsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("curve", help="solve the points of the paper's eq. (10) with the exact IK and print them")
    p.add_argument("--model", default=DEFAULT_MODEL, help="MJCF model (default: %(default)s)")
    p.add_argument("--finger", default=None, help="finger name in a hand model")
    p.add_argument("--points", type=int, default=21, help="number of points (default: %(default)s)")
    p.set_defaults(func=_curve)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HandsimError as exc:
        print(f"handsim: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except (IKError, ValueError) as exc:
        print(f"handsim: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
