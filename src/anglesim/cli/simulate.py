"""``anglesim simulate``: one trial, one parameter set, the files a user expects."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    VARIANT_CHOICES,
    add_model_options,
    add_output_option,
    add_quiet_option,
    add_recording_options,
    finite_float,
    model_from_args,
    positive_float,
    prepare_output,
    trial_from_args,
)


def run(args: argparse.Namespace) -> int:
    """Simulate the trial for each variant asked; write and print; return the exit code."""
    from anglesim.model.description import VARIANTS
    from anglesim.simulation.run import simulate

    from anglesim.recording.trial import check_release_time, recording_notes, recording_report

    prepare_output(args)
    from anglesim.recording.landmarks import model_with_landmarks

    model = model_from_args(args, [args.trial])
    trial = trial_from_args(args, args.trial, model)
    model = model_with_landmarks(model, [trial])  # the seat and contact points the recording measures
    if not args.quiet:
        for note in recording_notes(trial):
            print(note)
    variants = VARIANTS if args.variant == "all" else (args.variant,)
    values = trial_values(args.parameters, trial.name)
    if args.release_time is not None:
        values["ball_release_time"] = args.release_time
    if "ball_release_time" in values:
        where = ("--release-time" if args.release_time is not None
                 else f"{args.parameters}: trial {trial.name}'s ball_release_time")
        check_release_time(trial, values["ball_release_time"], where, also=search_range_note())
    interval = None if args.output_rate is None else 1.0 / args.output_rate
    out = Path(args.out)
    done = {}
    for variant in variants:
        simulation = simulate(model, trial, variant, parameters=args.parameters, values=values,
                              output_interval_s=interval, max_step_s=args.max_step, activations=args.activations,
                              strength=args.strength)
        folder = out / variant if len(variants) > 1 else out
        extra = {"parameters": str(args.parameters), "recording": recording_report(trial)}
        if args.activations is not None:
            extra.update(activations=str(args.activations), strength=str(args.strength))
        simulation.write(folder, extra=extra)
        done[variant] = simulation
        if not simulation.success:
            print(f"anglesim simulate: {variant} did not succeed: {simulation.message} (written to {folder})",
                  file=sys.stderr)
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
    from anglesim.simulation.torque import TorqueSimulationResult

    results = {variant: s.result for variant, s in done.items()}
    gravity = next(iter(done.values())).simulator.model.gravity_m_per_s2
    plots.plot_ground_reaction(results, out / "ground_reaction_force.png", recorded=(trial.times_s, trial.grf_N),
                               title=f"trial {args.trial}", gravity_m_per_s2=gravity)
    plots.plot_kinematics(results, out / "kinematics.png")
    for variant, s in done.items():
        folder = out / variant if len(done) > 1 else out
        plots.plot_contact_forces(s.result, folder / "contact_forces.png")
        if isinstance(s.result, TorqueSimulationResult):
            continue  # its joint torques are in timeseries.csv; the figures below read a prescribed shape
        if s.success:
            loads = joint_loads(s.simulator, s.result)
            plots.plot_joint_moments(s.simulator, loads.moment_Nm, s.result.time_s, folder / "joint_moments.png")
        plots.animate_stick_figure(s.simulator, s.result, folder / "stick_figure.gif", every=2)
    if not args.quiet:
        print(f"plots -> {out}")


def search_range_note(bounds: str | None = None) -> str:
    """What fit and evaluate search for the release time, from the bounds file (the bundled one
    by default), for a message about a release time."""
    from anglesim.search.space import load_bounds

    raw = load_bounds(bounds)
    spec = raw.get("trial", {}).get("ball_release_time", {})
    if "half_width" not in spec or "evaluation_half_width" not in spec:
        return ""
    return (f"fit searches the recorded release ± {1e3 * spec['half_width']:g} ms, evaluate "
            f"± {1e3 * spec['evaluation_half_width']:g} ms ({Path(raw['_source']).name})")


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
                   help="a trial: reference:N (the bundled bowler; default reference:1), synthetic:K (the "
                        "engine's own, with known parameters) or a C3D file")
    add_recording_options(p)
    add_model_options(p, (*VARIANT_CHOICES, "all"))
    p.add_argument("--parameters", default="paper",
                   help="viscoelastic parameter TOML (a fit's parameters.toml: its values for this trial are "
                        "used too), or 'paper' for the paper's Table 2 values of the variant")
    p.add_argument("--release-time", type=finite_float, default=None,
                   help="ball release time, s on the recording's clock, within the simulated phase (front-foot "
                        "contact to 10 frames after the recorded release; else refused, exit 2); default: the "
                        "parameter file's for the trial, else the trial's")
    p.add_argument("--output-rate", type=positive_float, default=None,
                   help="output samples per second (default: the recording's frame rate)")
    p.add_argument("--max-step", type=positive_float, default=1e-4, help="largest integration step, s (default 1e-4)")
    p.add_argument("--activations", default=None,
                   help="an activation TOML file (docs/model.md, 'Torque drive'): simulate the torque-driven model "
                        "it names (torque_driven = [...]) or the model's drive = \"torque\" joints with it")
    p.add_argument("--strength", default="male_fast_bowler",
                   help="the torque generators' strength preset, bundled name or TOML path (default male_fast_bowler)")
    add_output_option(p, "simulation-output")
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures and the animation")
    add_quiet_option(p)
    p.set_defaults(func=run)
    return p
