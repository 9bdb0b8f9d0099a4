"""``anglesim simulate``: one trial, one parameter set, the files a user expects."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    VARIANT_CHOICES,
    add_model_options,
    add_quiet_option,
    add_output_option,
    add_recording_options,
    finite_float,
    model_from_args,
    positive_float,
    prepare_output,
    recording_options,
)


def run(args: argparse.Namespace) -> int:
    """Simulate the trial for each variant asked; write and print; return the exit code."""
    from anglesim.model.description import VARIANTS
    from anglesim.model.parameters import check_shared, load_parameters, paper_parameters
    from anglesim.simulation.output import write_result
    from anglesim.simulation.trials import load_trial

    prepare_output(args)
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
        per_trial = dict(trial.per_trial) | trial_values(args.parameters, trial.name)
        if args.release_time is not None:
            per_trial["ball_release_time"] = args.release_time
        result = sim.run(shared, per_trial)
        folder = out / variant if len(variants) > 1 else out
        paths = write_result(sim, result, folder, extra={"trial": trial.name, "parameters": str(args.parameters)})
        results[variant], sims[variant] = result, sim
        if not result.success:
            failed = True
            print(f"anglesim simulate: {variant} did not succeed: {result.message} (written to {folder})",
                  file=sys.stderr)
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


def trial_values(parameters: str, trial: str) -> dict[str, float]:
    """The per-trial values the parameter file gives ``trial`` (a fit's ``[trials."NAME"]``
    table, or top-level values for any trial); a file with values for other trials only
    is refused, naming them."""
    from anglesim.model.parameters import ParameterError, load_trial_values

    if parameters == "paper":
        return {}
    values = load_trial_values(parameters)
    if trial in values:
        return values[trial]
    if "" in values:
        return values[""]
    if values:
        raise ParameterError(f"{parameters}: per-trial values for {', '.join(values)}, none for trial {trial}: "
                             f"simulate one of those trials, or give {trial}'s values in a [trials.\"{trial}\"] table")
    return {}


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
                   help="viscoelastic parameter TOML (a fit's parameters.toml: its values for this trial are "
                        "used too), or 'paper' for the paper's Table 2 values of the variant")
    p.add_argument("--release-time", type=finite_float, default=None,
                   help="ball release time, s (default: the parameter file's for the trial, else the trial's)")
    p.add_argument("--output-rate", type=positive_float, default=None,
                   help="output samples per second (default: the recording's frame rate)")
    p.add_argument("--max-step", type=positive_float, default=1e-4, help="largest integration step, s (default 1e-4)")
    add_output_option(p, "simulation-output")
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures and the animation")
    add_quiet_option(p)
    p.set_defaults(func=run)
    return p
