"""``anglesim simulate``: one trial, one parameter set, the files a user expects."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    VARIANT_CHOICES,
    add_model_options,
    add_quiet_option,
    add_recording_options,
    model_from_args,
    trial_from_args,
)


def run(args: argparse.Namespace) -> int:
    """Simulate the trial for each variant asked; write and print; return the exit code."""
    from anglesim.model.description import VARIANTS
    from anglesim.simulation.run import simulate

    model = model_from_args(args, [args.trial])
    trial = trial_from_args(args, args.trial, model)
    variants = VARIANTS if args.variant == "all" else (args.variant,)
    values = None if args.release_time is None else {"ball_release_time": args.release_time}
    interval = None if args.output_rate is None else 1.0 / args.output_rate
    out = Path(args.out)
    done = {}
    for variant in variants:
        simulation = simulate(model, trial, variant, parameters=args.parameters, values=values,
                              output_interval_s=interval, max_step_s=args.max_step)
        folder = out / variant if len(variants) > 1 else out
        simulation.write(folder, extra={"parameters": str(args.parameters)})
        done[variant] = simulation
        if not args.quiet:
            speed = simulation.ball_release_speed
            s = simulation.summary()
            print(f"{variant}: {simulation.message}; peak vertical force {simulation.peak_vertical_force_bw:.2f} BW "
                  f"at {s['peak_vertical_grf_time_s'] * 1000:.0f} ms; ball release speed "
                  f"{'-' if not math.isfinite(speed) else f'{speed:.1f} m/s'} -> {folder}")
    if args.plots:
        _plots(done, trial, out, args)
    return EXIT_OK if all(s.success for s in done.values()) else EXIT_FAILED


def _plots(done: dict, trial, out: Path, args: argparse.Namespace) -> None:  # noqa: ANN001
    from anglesim import plots
    from anglesim.simulation.mechanics import joint_loads

    results = {variant: s.result for variant, s in done.items()}
    plots.plot_ground_reaction(results, out / "ground_reaction_force.png", recorded=(trial.times_s, trial.grf_N),
                               title=f"trial {args.trial}")
    plots.plot_kinematics(results, out / "kinematics.png")
    for variant, s in done.items():
        folder = out / variant if len(done) > 1 else out
        plots.plot_contact_forces(s.result, folder / "contact_forces.png")
        if s.success:
            loads = joint_loads(s.simulator, s.result)
            plots.plot_joint_moments(s.simulator, loads.moment_Nm, s.result.time_s, folder / "joint_moments.png")
        plots.animate_stick_figure(s.simulator, s.result, folder / "stick_figure.gif", every=2)
    if not args.quiet:
        print(f"plots -> {out}")


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``simulate`` to the command line."""
    p = sub.add_parser("simulate", help="simulate one trial and write timeseries.csv, summary.json and plots",
                       description="Simulate one trial for a model variant and parameter file; write "
                                   "timeseries.csv and summary.json (one folder per variant with --variant all).")
    p.add_argument("--trial", default="reference:1",
                   help="a trial: reference:N (the bundled bowler; default reference:1), synthetic:K (the "
                        "engine's own, with known parameters) or a C3D file")
    add_recording_options(p)
    add_model_options(p, (*VARIANT_CHOICES, "all"))
    p.add_argument("--parameters", default="paper",
                   help="viscoelastic parameter TOML, or 'paper' for the paper's Table 2 values of the variant")
    p.add_argument("--release-time", type=float, default=None, help="ball release time, s (default: the trial's)")
    p.add_argument("--output-rate", type=float, default=None,
                   help="output samples per second (default: the recording's frame rate)")
    p.add_argument("--max-step", type=float, default=1e-4, help="largest integration step, s (default 1e-4)")
    p.add_argument("--out", default="simulation-output", help="output folder (default ./simulation-output)")
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures and the animation")
    add_quiet_option(p)
    p.set_defaults(func=run)
    return p
