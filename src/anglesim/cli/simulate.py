"""``anglesim simulate``: one trial, one parameter set, the files a user expects."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    VARIANT_CHOICES,
    add_model_options,
    add_quiet_option,
    add_recording_options,
    model_from_args,
    recording_options,
)


def run(args: argparse.Namespace) -> int:
    """Simulate the trial for each variant asked; write and print; return the exit code."""
    from anglesim.model.description import VARIANTS
    from anglesim.model.parameters import check_shared, load_parameters, paper_parameters
    from anglesim.simulation.output import write_result
    from anglesim.simulation.trials import load_trial

    model = model_from_args(args, [args.trial])
    variants = VARIANTS if args.variant == "all" else (args.variant,)
    out = Path(args.out)
    results = {}
    sims = {}
    failed = False
    for variant in variants:
        shared = paper_parameters(variant) if args.parameters == "paper" else load_parameters(args.parameters)
        shared = check_shared(model, shared, where=str(args.parameters))
        trial = load_trial(args.trial, model, variant, shared, output_rate_hz=args.output_rate,
                           **recording_options(args))
        sim = trial.simulator(max_step_s=args.max_step)
        per_trial = dict(trial.per_trial)
        if args.release_time is not None:
            per_trial["ball_release_time"] = args.release_time
        result = sim.run(shared, per_trial)
        folder = out / variant if len(variants) > 1 else out
        paths = write_result(sim, result, folder, extra={"trial": trial.name, "parameters": str(args.parameters)})
        results[variant], sims[variant] = result, sim
        failed |= not result.success
        if not args.quiet:
            s = json.loads(paths["summary"].read_text())
            speed = s["ball_release_speed_m_per_s"]
            print(f"{variant}: {result.message}; peak vertical force "
                  f"{s['peak_vertical_grf_body_weights']:.2f} BW at {s['peak_vertical_grf_time_s'] * 1000:.0f} ms; "
                  f"ball release speed {'-' if speed is None else f'{speed:.1f} m/s'} -> {folder}")
    if args.plots:
        from anglesim import plots
        from anglesim.simulation.mechanics import joint_loads

        plots.plot_ground_reaction(results, out / "ground_reaction_force.png", title=f"trial {args.trial}")
        plots.plot_kinematics(results, out / "kinematics.png")
        for variant, r in results.items():
            folder = out / variant if len(variants) > 1 else out
            plots.plot_contact_forces(r, folder / "contact_forces.png")
            if r.success:
                loads = joint_loads(sims[variant], r)
                plots.plot_joint_moments(sims[variant], loads.moment_Nm, r.time_s, folder / "joint_moments.png")
            plots.animate_stick_figure(sims[variant], r, folder / "stick_figure.gif", every=2)
        if not args.quiet:
            print(f"plots -> {out}")
    return EXIT_FAILED if failed else EXIT_OK


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``simulate`` to the command line."""
    p = sub.add_parser("simulate", help="simulate one trial and write timeseries.csv, summary.json and plots",
                       description="Simulate one trial for a model variant and parameter file; write "
                                   "timeseries.csv and summary.json (one folder per variant with --variant all).")
    p.add_argument("--trial", default="reference:1",
                   help="a trial of the bundled reference bowler ('reference:1', default), a C3D file, or "
                        "'synthetic' (a formula-built phase)")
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
