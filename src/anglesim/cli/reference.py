"""``anglesim reference build --seed N --out DIR``: rebuild the bundled reference recordings.

Needs the optional extra ``anglesim[reference]`` (mujoco); without it the command says
what to install and exits 2.
"""

from __future__ import annotations

import argparse

from anglesim.cli.options import EXIT_OK, add_quiet_option, finite_float, positive_int
from anglesim.reference.defaults import DEFAULT_SEED, DEFAULT_TRIALS


def run_build(args: argparse.Namespace) -> int:
    """Build the reference trials into ``args.out``; print one line a trial."""
    from anglesim.files import prepare_output

    prepare_output(args.out, "--out")  # before minutes of simulation (and before mujoco is needed)
    from anglesim.reference import build_family_member, build_reference

    if args.separation_scale is None:
        rows = build_reference(args.out, seed=args.seed, n_trials=args.trials)
    else:
        rows = build_family_member(args.out, args.separation_scale)
    for row in rows if not args.quiet else ():
        m = row["metrics"]
        print(f"{row['name']}: Fz {m['peak_vertical_bw']:.2f} BW @ {1000 * m['peak_vertical_time']:.0f} ms, "
              f"braking {m['peak_braking_bw']:.2f} BW @ {1000 * m['peak_braking_time']:.0f} ms, "
              f"ball {m['release_speed']:.1f} m/s, FFC-release {1000 * m['ffc_to_release']:.0f} ms"
              + (f"; separations within {1000 * row['family']['separation_error_m']:.1f} mm of K times the "
                 f"bundled ({row['family']['corrections']} corrections)" if "family" in row else ""))
    return EXIT_OK


def separation_scale(text: str) -> float:
    """An argparse type: a family member's K, a finite number of at least 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is not allowed: a separation scale is at least 0")
    return value


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``reference build`` to the command line."""
    ref = sub.add_parser("reference", help="the 3D MuJoCo reference bowler (needs anglesim[reference])")
    steps = ref.add_subparsers(dest="reference_command", metavar="STEP", required=True)
    b = steps.add_parser("build", help="simulate and write the reference C3D recordings")
    b.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"variation/noise seed ({DEFAULT_SEED})")
    b.add_argument("--out", required=True, help="output directory")
    b.add_argument("--trials", type=positive_int, default=DEFAULT_TRIALS, help=f"number of trials ({DEFAULT_TRIALS})")
    b.add_argument("--separation-scale", type=separation_scale, default=None, metavar="K",
                   help="rebuild the bundled deliveries with the pelvis and shoulder-girdle rotations turned "
                        "so that the projected hip and shoulder separations are K times the bundled "
                        "ones (e.g. 0, 0.5, 1, 1.5)")
    add_quiet_option(b)
    b.set_defaults(func=run_build)
    return ref
