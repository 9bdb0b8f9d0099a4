"""Figures a biomechanist would rather look at: forces, angles, velocities, stick figures.

Every function takes the package's public objects (a :class:`Simulation`, or a mapping
variant -> Simulation; a :class:`RecordedTrial`; a study's outcome,
:func:`anglesim.study.run.run_study`) and returns a matplotlib ``Figure`` (the stick
figure: its animation). Given a ``path``, it also saves the figure there (atomically) and
lets pyplot forget it, so that a program drawing dozens holds none open; the Figure
returned stays whole. A body weight is the athlete's mass times the gravity of the model
that simulated, read from the objects. The backend is the user's: importing this module
chooses none (a notebook keeps its own; the command line picks Agg). Degrees and body
weights appear here, at the edge, never inside the package.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.figure import Figure

from anglesim.files import atomic_path
from anglesim.model.trial import RecordedTrial
from anglesim.simulation.mechanics import joint_loads
from anglesim.simulation.mechanics import stick_figure as stick_figure_lines
from anglesim.simulation.run import Simulation
from anglesim.simulation.simulate import SimulationResult

VARIANT_COLOURS = {"PM": "#d95f02", "HM": "#7570b3", "TM": "#1b9e77"}
# A study of several models labels a variant "<variant> <model>": the paper's one-piece
# model keeps the variants' colours, another model takes darker ones of the same hue.
_OTHER_MODEL_COLOURS = {"PM": "#8c3a00", "HM": "#3f3a7a", "TM": "#0b5c44"}
_PAPER_MODEL = "fast_bowler"


def variant_colour(label: str) -> str | None:
    """The colour of a variant label (``PM``, or ``PM <model>`` in a study of several models)."""
    variant, _, model = label.partition(" ")
    if not model or model == _PAPER_MODEL:
        return VARIANT_COLOURS.get(variant)
    return _OTHER_MODEL_COLOURS.get(variant)


def _done(fig: Figure, path: str | Path | None) -> Figure:
    """``fig``, saved to ``path`` first where one is given (and then released by pyplot)."""
    if path is not None:
        with atomic_path(Path(path)) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
        plt.close(fig)
    return fig


def _runs(simulated: Any) -> dict[str, Any]:
    """variant -> Simulation (or SimulationResult) from one or a mapping of them."""
    if isinstance(simulated, (Simulation, SimulationResult)):
        return {_result(simulated).variant: simulated}
    return dict(simulated)


def _result(run: Any) -> SimulationResult:
    return run.result if isinstance(run, Simulation) else run


def _gravity(runs: Mapping[str, Any]) -> float:
    """The one gravity the simulations ran under, m/s^2 (a figure in body weights needs one)."""
    gravity = {s.simulator.model.gravity_m_per_s2 for s in runs.values()}
    if len(gravity) != 1:
        raise ValueError(f"the simulations ran under different gravities ({sorted(gravity)} m/s^2): one figure "
                         "in body weights needs one")
    return _checked_gravity(gravity.pop())


def _checked_gravity(g: float) -> float:
    if not np.isfinite(g) or g <= 0:
        raise ValueError(f"the model's gravity must be a finite number greater than 0 (m/s^2), not {g!r}")
    return float(g)


def _force_axes(axes, unit: str = "BW") -> None:  # noqa: ANN001
    for ax, name in zip(axes, ("horizontal", "vertical")):
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(f"{name} force ({unit})")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.grid(alpha=0.3)


def ground_reaction(simulated: Simulation | Mapping[str, Simulation], trial: RecordedTrial | None = None,
                    path: str | Path | None = None) -> Figure:
    """Horizontal and vertical ground reaction force, body weights, per variant, beside
    the recorded one of ``trial`` (dashed).

    Parameters
    ----------
    simulated : Simulation or mapping variant -> Simulation
        What :func:`anglesim.simulation.run.simulate` returned (one, or one per variant).
    trial : RecordedTrial, optional
        The recording whose force is drawn dashed.
    path : path, optional
        Where to save the figure (PNG).
    """
    runs = _runs(simulated)
    g = _gravity(runs)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for variant, s in runs.items():
        bw = s.result.athlete_mass_kg * g
        for k, ax in enumerate(axes):
            ax.plot(s.result.time_s * 1000, s.result.grf_N[:, k] / bw, color=variant_colour(variant),
                    label=f"{variant} simulated")
    if trial is not None:
        bw = next(iter(runs.values())).result.athlete_mass_kg * g
        for k, ax in enumerate(axes):
            ax.plot(trial.times_s * 1000, trial.grf_N[:, k] / bw, "k--", label="recorded")
        fig.suptitle(f"trial {trial.name}")
    _force_axes(axes)
    axes[1].legend(frameon=False)
    return _done(fig, path)


def contact_forces(simulation: Simulation | SimulationResult, path: str | Path | None = None) -> Figure:
    """Horizontal and vertical force at each contact point, N."""
    r = _result(simulation)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for name, f in r.contact_grf_N.items():
        for k, ax in enumerate(axes):
            ax.plot(r.time_s * 1000, f[:, k], label=name)
    _force_axes(axes, "N")
    axes[1].legend(frameon=False)
    fig.suptitle(f"{r.variant}: force at each contact point")
    return _done(fig, path)


def kinematics(simulated: Simulation | SimulationResult | Mapping[str, Any], trial: RecordedTrial | None = None,
               path: str | Path | None = None) -> Figure:
    """Trunk orientation (deg), mass-centre velocity and ball speed (m/s) per variant;
    the recorded ones of ``trial`` dashed (its ball speed at release as a dot)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4), sharex=True)
    for variant, run in _runs(simulated).items():
        r, c = _result(run), variant_colour(variant)
        t = r.time_s * 1000
        axes[0].plot(t, np.degrees(r.trunk_orientation_rad), color=c, label=variant)
        axes[1].plot(t, r.com_velocity_m_per_s[:, 0], color=c, label=f"{variant} horizontal")
        axes[1].plot(t, r.com_velocity_m_per_s[:, 1], color=c, ls=":", label=f"{variant} vertical")
        axes[2].plot(t, np.linalg.norm(r.ball_velocity_m_per_s, axis=1), color=c, label=variant)
        if np.isfinite(r.ball_release_time_s):
            axes[2].axvline(r.ball_release_time_s * 1000, color=c, lw=0.8, ls="--")
    if trial is not None:
        t = trial.times_s * 1000
        axes[0].plot(t, np.degrees(trial.trunk_orientation_rad), "k--", label="recorded")
        axes[1].plot(t, trial.com_velocity_m_per_s[:, 0], "k--", label="recorded")
        axes[1].plot(t, trial.com_velocity_m_per_s[:, 1], "k:", label="recorded vertical")
        speed = float(np.linalg.norm(trial.ball_release_velocity_m_per_s))
        if math.isfinite(speed) and math.isfinite(trial.ball_release_time_s):
            axes[2].plot([trial.ball_release_time_s * 1000], [speed], "ko", label="recorded at release")
    for ax, label in zip(axes, ("trunk orientation (deg)", "mass-centre velocity (m/s)", "ball speed (m/s)")):
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(frameon=False, fontsize=8)
    return _done(fig, path)


def joint_moments(simulation: Simulation, path: str | Path | None = None,
                  joints: Sequence[str] | None = None) -> Figure:
    """The net joint moments the drive requires, N m (:func:`anglesim.simulation.mechanics.joint_loads`)."""
    loads = joint_loads(simulation.simulator, simulation.result)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name in joints or loads.moment_Nm:
        ax.plot(simulation.result.time_s * 1000, loads.moment_Nm[name], label=name)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("net joint moment (N m)")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8, ncol=2)
    ax.set_title(f"{simulation.result.variant}: moments the drive requires")
    return _done(fig, path)


def stick_figure(simulation: Simulation, path: str | Path | None = None, trial: RecordedTrial | None = None,
                 every: int = 1, fps: int = 15) -> FuncAnimation:
    """The simulated stick figure as an animation (a GIF where ``path`` is given), with the
    recorded landmarks of ``trial`` (projected, at the result's samples) as grey dots.

    Returns the animation, which holds its figure (an animation is not one figure); in a
    notebook ``IPython.display.HTML(animation.to_jshtml())`` plays it.
    """
    sim, result = simulation.simulator, simulation.result
    lines = stick_figure_lines(sim, result)
    recorded = dict(trial.projected_points) if trial is not None and trial.projected_points else None
    xs = np.concatenate([np.concatenate([a[:, 0], b[:, 0]]) for a, b in lines.values()])
    ys = np.concatenate([np.concatenate([a[:, 1], b[:, 1]]) for a, b in lines.values()])
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.set_xlim(np.nanmin(xs) - 0.3, np.nanmax(xs) + 0.3)
    ax.set_ylim(min(-0.05, np.nanmin(ys) - 0.1), np.nanmax(ys) + 0.3)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.5")
    ax.set_xlabel("forward (m)")
    ax.set_ylabel("up (m)")
    artists = {name: ax.plot([], [], "-", lw=3 if "trunk" in name else 2,
                             color="0.2" if name.startswith(("left", "trunk")) else "tab:blue")[0] for name in lines}
    ball, = ax.plot([], [], "o", color="tab:red", ms=6)
    dots, = ax.plot([], [], ".", color="0.6", ms=6)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes)

    def draw(i: int):
        for name, (a, b) in lines.items():
            artists[name].set_data([a[i, 0], b[i, 0]], [a[i, 1], b[i, 1]])
        ball.set_data([result.ball_position_m[i, 0]], [result.ball_position_m[i, 1]])
        if recorded:
            pts = np.array([p[min(i, len(p) - 1)] for p in recorded.values()])
            dots.set_data(pts[:, 0], pts[:, 1])
        label.set_text(f"{result.variant}  t = {result.time_s[i] * 1000:.0f} ms")
        return [*artists.values(), ball, dots, label]

    anim = FuncAnimation(fig, draw, frames=range(0, result.time_s.size, max(1, every)), blit=True)
    if path is not None:
        with atomic_path(Path(path)) as tmp:
            anim.save(tmp, writer=PillowWriter(fps=fps))
        plt.close(fig)
    return anim


# -- a study's figures (its outcome: variants by label, each with its simulations) ----------

def _trials_of(study: Any, label: str) -> Mapping[str, RecordedTrial]:
    """The trials as prepared for a variant label's model (a study of one model: its trials)."""
    return study.trials_of(label) if hasattr(study, "trials_of") else study.trials


def _study_gravity(study: Any, label: str) -> float:
    return _checked_gravity(next(iter(study.variants[label].simulators.values())).model.gravity_m_per_s2)


def representative_trial(study: Any, label: str) -> str:
    """The trial whose F1 is nearest its variant's mean F1 (as the paper's Figure 4)."""
    scores = study.variants[label].scores
    mean = np.mean([s.F1 for s in scores])
    return min(scores, key=lambda s: abs(s.F1 - mean) if math.isfinite(s.F1) else math.inf).trial


def figure4(study: Any, path: str | Path | None = None) -> Figure:
    """The paper's Figure 4: simulated (solid) and recorded (dashed) horizontal and
    vertical ground reaction force, body weights, one row per variant, on each variant's
    :func:`representative_trial`."""
    n = len(study.variants)
    fig, axes = plt.subplots(n, 2, figsize=(11, 3.2 * n), sharex=True, squeeze=False)
    for row, label in enumerate(study.variants):
        name = representative_trial(study, label)
        r, rec = study.variants[label].simulations[name], _trials_of(study, label)[name]
        bw = r.athlete_mass_kg * _study_gravity(study, label)
        for k in range(2):
            axes[row, k].plot(r.time_s * 1000, r.grf_N[:, k] / bw, color=variant_colour(label),
                              label=f"{label} simulated")
            axes[row, k].plot(rec.times_s * 1000, rec.grf_N[:, k] / bw, "k--", label=f"recorded ({rec.name})")
        _force_axes(axes[row])
        axes[row, 1].legend(frameon=False, fontsize=8)
        axes[row, 0].set_title(label, loc="left", fontsize=10)
    return _done(fig, path)


def trial_marks(trial: RecordedTrial) -> dict[str, float | None]:
    """The recording's instants drawn on a trial's force figure: contact, the lab's release
    (the recorded event) and, where the recording knows it, the true release, s."""
    events = dict(trial.events)
    return {"contact": events.get("front_foot_contact", trial.t_start),
            "lab release": events.get("ball_release", trial.ball_release_time_s),
            "true release": (trial.metadata or {}).get("true_ball_release_s")}


def trial_forces(study: Any, trial_name: str, path: str | Path | None = None) -> Figure:
    """One trial's horizontal and vertical ground reaction force, body weights: recorded
    dashed, each variant's simulation solid, each variant's release (its fitted value)
    dotted and foot-off (all contact points off the ground) dash-dotted in its colour, and
    the recording's :func:`trial_marks` as grey lines."""
    labels = [v for v, o in study.variants.items() if trial_name in o.simulations]
    recorded = _trials_of(study, labels[0])[trial_name] if labels else study.trials[trial_name]
    g = _study_gravity(study, labels[0]) if labels else _checked_gravity(study.model.gravity_m_per_s2)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharex=True)
    mass = study.variants[labels[0]].simulations[trial_name].athlete_mass_kg if labels else recorded.athlete_mass_kg
    bw = mass * g
    for k, ax in enumerate(axes):
        ax.plot(recorded.times_s * 1000, recorded.grf_N[:, k] / bw, "k--", label="recorded")
        for label in labels:
            r, colour = study.variants[label].simulations[trial_name], variant_colour(label)
            ax.plot(r.time_s * 1000, r.grf_N[:, k] / bw, color=colour, label=f"{label} simulated")
            if np.isfinite(r.ball_release_time_s):
                ax.axvline(r.ball_release_time_s * 1000, color=colour, ls=":", lw=1)
            off = foot_off_time(r)
            if off is not None:
                ax.axvline(off * 1000, color=colour, ls="-.", lw=1)
        for j, (mark, t) in enumerate(trial_marks(recorded).items()):
            if t is not None and np.isfinite(t):
                ax.axvline(t * 1000, color=str(0.25 + 0.2 * j), lw=1)
                if k == 1:
                    ax.text(t * 1000, ax.get_ylim()[1] * (0.95 - 0.08 * j), f" {mark}", fontsize=7,
                            color=str(0.25 + 0.2 * j))
    _force_axes(axes)
    axes[1].legend(frameon=False, fontsize=7)
    fig.suptitle(f"{recorded.name}: ground reaction force (dotted: simulated release; dash-dotted: simulated "
                 "foot-off)", fontsize=9)
    return _done(fig, path)


def foot_off_time(result: SimulationResult) -> float | None:
    """The first sample after touch-down at which no contact point is in contact, s
    (None if the foot stays down, or never touched, within the phase)."""
    if not result.in_contact:
        return None
    down = np.any(np.stack(list(result.in_contact.values())), axis=0)
    if not down.any():
        return None
    first = int(np.argmax(down))
    off = np.nonzero(~down[first:])[0]
    return float(result.time_s[first + off[0]]) if off.size else None


def release_velocities(study: Any, path: str | Path | None = None) -> Figure:
    """Ball release velocity vectors (m/s, horizontal and vertical in the plane), one panel
    per trial around the arrow heads: recorded black, each variant's simulation in its
    colour."""
    names = list(dict.fromkeys(n for o in study.variants.values() for n in o.simulations))
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(3.6 * max(1, len(names)), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        labels = [v for v, o in study.variants.items() if name in o.simulations]
        rec = _trials_of(study, labels[0])[name].ball_release_velocity_m_per_s
        vectors = [("recorded", np.asarray(rec, dtype=float), "k")]
        vectors += [(v, np.asarray(study.variants[v].simulations[name].ball_release_velocity_m_per_s, dtype=float),
                     variant_colour(v)) for v in labels]
        finite = [v for _, v, _ in vectors if np.all(np.isfinite(v))]
        for label, vec, colour in vectors:
            if np.all(np.isfinite(vec)):
                ax.annotate("", xy=(vec[0], vec[1]), xytext=(0, 0),
                            arrowprops=dict(arrowstyle="->", color=colour, lw=1.5))
                ax.plot([vec[0]], [vec[1]], "o", ms=3, color=colour, label=f"{label} ({np.hypot(*vec):.1f} m/s)")
        # around the arrow heads, where the vectors differ (the arrows come from the origin)
        centre = finite[0] if finite else np.zeros(2)
        half = max([1.5] + [1.3 * float(np.hypot(*(v - centre))) for v in finite])
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.set_xlabel("forward (m/s)")
        ax.set_ylabel("up (m/s)")
        ax.set_title(name, loc="left", fontsize=9)
        ax.legend(frameon=False, fontsize=7, loc="lower left")
        ax.grid(alpha=0.3)
    return _done(fig, path)


def convergence(study: Any, path: str | Path | None = None) -> Figure:
    """Each independent search's best score against the simulations it had run, one panel
    per stage (determination, evaluation)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), squeeze=False)
    for ax, stage in zip(axes[0], ("determination", "evaluation")):
        for label, o in study.variants.items():
            fits = [o.determination] if stage == "determination" else (o.evaluations or [o.evaluation])
            searches = [(r, len(f.trials)) for f in fits for r in f.searches]
            for k, (search, trials) in enumerate(searches):
                if not search.history:
                    continue
                n = np.array([h[0] for h in search.history], dtype=float) * trials
                best = np.array([h[1] for h in search.history], dtype=float)
                ax.step(n, best, where="post", color=variant_colour(label), alpha=0.85, lw=1.2,
                        label=label if k == 0 else None)
        ax.set_xscale("log")
        ax.set_xlabel("simulations")
        ax.set_ylabel("best score so far (F + penalties)")
        ax.set_title(stage, loc="left", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(frameon=False, fontsize=8)
    return _done(fig, path)


def dose_response(rows: Sequence[Mapping], path: str | Path | None = None) -> Figure:
    """Combined F and F1-F4 per variant against the separation scale K (the known-answer
    family), and the determination's objective with its range over the independent
    searches (a vertical bar from the worst search's best to the best's).

    ``rows`` are a dose-response's results (:func:`anglesim.study.dose.dose_rows`): ``K``,
    ``variant``, ``F``..``F4``, ``determination_F``, ``searches_F_min``, ``searches_F_max``.
    """
    components = (("determination_F", "determination F (%), searches' range"), ("F", "combined F (%)"),
                  ("F1", "F1 (%)"), ("F2", "F2 (%)"), ("F3", "F3 (°)"), ("F4", "F4 (%)"))
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.4))
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    for ax, (c, label) in zip(axes.flat, components):
        for i, v in enumerate(variants):
            own = sorted((r for r in rows if r["variant"] == v), key=lambda r: r["K"])
            k = np.array([r["K"] for r in own])
            ax.plot(k, [r[c] for r in own], "o-", color=variant_colour(v), label=v)
            if c == "determination_F":
                dx = 0.015 * (i - 1) * max(1.0, float(np.ptp(k)) if k.size else 1.0)
                ax.vlines(k + dx, [r["searches_F_min"] for r in own], [r["searches_F_max"] for r in own],
                          color=variant_colour(v), alpha=0.5, linewidth=3)
        ax.set_xlabel("separation scale K")
        ax.set_title(label, fontsize=10)
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    return _done(fig, path)


__all__ = ["contact_forces", "convergence", "dose_response", "figure4", "foot_off_time", "ground_reaction",
           "joint_moments", "kinematics", "release_velocities", "representative_trial", "stick_figure",
           "trial_forces", "trial_marks", "variant_colour"]
