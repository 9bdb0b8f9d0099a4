"""Figures a biomechanist would rather look at: forces, angles, velocities, stick figures.

Degrees and body weights appear here, at the edge, never inside the package. Every
function takes results (and, where there is one, the recording to compare with) and
writes a PNG or GIF through matplotlib's non-interactive back end.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from anglesim.files import atomic_path  # noqa: E402
from anglesim.simulation.mechanics import stick_figure  # noqa: E402
from anglesim.model.trial import RecordedTrial  # noqa: E402
from anglesim.simulation.run import Simulation  # noqa: E402
from anglesim.simulation.simulate import SimulationResult, Simulator  # noqa: E402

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


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def _body_weight_N(mass_kg: float, gravity_m_per_s2: float) -> float:
    """A body weight, N, under the model's gravity (a result does not carry it, so the
    caller passes the model's ``gravity_m_per_s2``)."""
    g = float(gravity_m_per_s2)
    if not np.isfinite(g) or g <= 0:
        raise ValueError(f"gravity_m_per_s2 must be a finite number greater than 0 (m/s^2), not {gravity_m_per_s2!r}")
    return float(mass_kg) * g


def plot_ground_reaction(results: Mapping[str, SimulationResult], path: str | Path,
                         recorded: tuple[np.ndarray, np.ndarray] | None = None, title: str = "", *,
                         gravity_m_per_s2: float) -> Path:
    """Horizontal and vertical ground reaction force, in body weights, per variant.

    ``recorded`` is ``(time_s, force_N (n, 2))`` of the recording, drawn dashed. A body
    weight is the athlete's mass times ``gravity_m_per_s2``, the model's gravity (m/s^2:
    ``model.gravity_m_per_s2``), the one the simulation ran under.
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for variant, r in results.items():
        bw = _body_weight_N(r.athlete_mass_kg, gravity_m_per_s2)
        colour = variant_colour(variant)
        for k, ax in enumerate(axes):
            ax.plot(r.time_s * 1000, r.grf_N[:, k] / bw, color=colour, label=f"{variant} simulated")
    if recorded is not None:
        bw = _body_weight_N(next(iter(results.values())).athlete_mass_kg, gravity_m_per_s2)
        for k, ax in enumerate(axes):
            ax.plot(recorded[0] * 1000, recorded[1][:, k] / bw, "k--", label="recorded")
    for ax, name in zip(axes, ("horizontal", "vertical")):
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(f"{name} force (body weights)")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.grid(alpha=0.3)
    axes[1].legend(frameon=False)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def ground_reaction(simulated: Simulation | Mapping[str, Simulation], trial: RecordedTrial | None,
                    path: str | Path) -> Path:
    """The simulated ground reaction force beside the recorded one of ``trial``.

    Parameters
    ----------
    simulated : Simulation or mapping variant -> Simulation
        What :func:`anglesim.simulation.run.simulate` returned (one, or one per variant).
    trial : RecordedTrial or None
        The recording whose force is drawn dashed (None: the simulation alone).
    path : path
        The PNG to write.
    """
    runs = {simulated.result.variant: simulated} if isinstance(simulated, Simulation) else dict(simulated)
    recorded = None if trial is None else (trial.times_s, trial.grf_N)
    title = "" if trial is None else f"trial {trial.name}"
    gravity = {s.simulator.model.gravity_m_per_s2 for s in runs.values()}
    if len(gravity) != 1:
        raise ValueError(f"the simulations ran under different gravities ({sorted(gravity)} m/s^2): one figure "
                         "in body weights needs one")
    return plot_ground_reaction({v: s.result for v, s in runs.items()}, path, recorded=recorded, title=title,
                                gravity_m_per_s2=gravity.pop())


def plot_contact_forces(result: SimulationResult, path: str | Path) -> Path:
    """Vertical and horizontal force at each contact point, N."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for name, f in result.contact_grf_N.items():
        axes[0].plot(result.time_s * 1000, f[:, 0], label=name)
        axes[1].plot(result.time_s * 1000, f[:, 1], label=name)
    for ax, name in zip(axes, ("horizontal", "vertical")):
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(f"{name} force (N)")
        ax.grid(alpha=0.3)
    axes[1].legend(frameon=False)
    fig.suptitle(f"{result.variant}: force at each contact point")
    return _save(fig, path)


def plot_kinematics(results: Mapping[str, SimulationResult], path: str | Path,
                    recorded: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None) -> Path:
    """Trunk orientation (deg), mass-centre velocity and ball velocity (m/s) per variant.

    ``recorded`` may hold ``trunk_orientation_deg``, ``com_velocity_m_per_s`` and
    ``ball_velocity_m_per_s`` as ``(time_s, values)``.
    """
    fig, axes = plt.subplots(1, 3, figsize=(15, 4), sharex=True)
    for variant, r in results.items():
        c = variant_colour(variant)
        t = r.time_s * 1000
        axes[0].plot(t, np.degrees(r.trunk_orientation_rad), color=c, label=variant)
        axes[1].plot(t, r.com_velocity_m_per_s[:, 0], color=c, label=f"{variant} horizontal")
        axes[1].plot(t, r.com_velocity_m_per_s[:, 1], color=c, ls=":", label=f"{variant} vertical")
        axes[2].plot(t, np.linalg.norm(r.ball_velocity_m_per_s, axis=1), color=c, label=variant)
        if np.isfinite(r.ball_release_time_s):
            axes[2].axvline(r.ball_release_time_s * 1000, color=c, lw=0.8, ls="--")
    if recorded:
        if "trunk_orientation_deg" in recorded:
            t, v = recorded["trunk_orientation_deg"]
            axes[0].plot(t * 1000, v, "k--", label="recorded")
        if "com_velocity_m_per_s" in recorded:
            t, v = recorded["com_velocity_m_per_s"]
            axes[1].plot(t * 1000, v[:, 0], "k--", label="recorded")
            axes[1].plot(t * 1000, v[:, 1], "k:", label="recorded vertical")
        if "ball_velocity_m_per_s" in recorded:
            t, v = recorded["ball_velocity_m_per_s"]
            axes[2].plot(t * 1000, np.linalg.norm(v, axis=1), "k--", label="recorded")
    labels = ("trunk orientation (deg)", "mass-centre velocity (m/s)", "ball speed (m/s)")
    for ax, lab in zip(axes, labels):
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(frameon=False, fontsize=8)
    return _save(fig, path)


def plot_joint_moments(sim: Simulator, moments: Mapping[str, np.ndarray], time_s: np.ndarray,
                       path: str | Path, joints: Sequence[str] | None = None) -> Path:
    """The net joint moments the drive requires, N m."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name in joints or moments:
        ax.plot(time_s * 1000, moments[name], label=name)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("net joint moment (N m)")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8, ncol=2)
    ax.set_title(f"{sim.variant}: moments the drive requires")
    return _save(fig, path)


def animate_stick_figure(sim: Simulator, result: SimulationResult, path: str | Path,
                         recorded: Mapping[str, np.ndarray] | None = None, every: int = 1, fps: int = 15) -> Path:
    """A GIF of the simulated stick figure (and the recorded joint centres, if given).

    ``recorded`` maps joint-centre names to projected (n, 2) positions at the result's
    sample times; they are drawn as grey dots.
    """
    lines = stick_figure(sim, result)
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
    frames = range(0, result.time_s.size, max(1, every))

    def draw(i: int):
        for name, (a, b) in lines.items():
            artists[name].set_data([a[i, 0], b[i, 0]], [a[i, 1], b[i, 1]])
        ball.set_data([result.ball_position_m[i, 0]], [result.ball_position_m[i, 1]])
        if recorded:
            pts = np.array([p[i] for p in recorded.values()])
            dots.set_data(pts[:, 0], pts[:, 1])
        label.set_text(f"{result.variant}  t = {result.time_s[i] * 1000:.0f} ms")
        return [*artists.values(), ball, dots, label]

    anim = FuncAnimation(fig, draw, frames=frames, blit=True)
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            anim.save(tmp, writer=PillowWriter(fps=fps))
    finally:
        plt.close(fig)
    return path


def plot_figure4(per_variant: Mapping[str, tuple[SimulationResult, object]], path: str | Path, *,
                 gravity_m_per_s2: float) -> Path:
    """The paper's Figure 4: simulated (solid) and recorded (dashed) horizontal and vertical
    ground reaction force, one row per variant, in body weights (mass times the model's
    ``gravity_m_per_s2``, m/s^2).

    ``per_variant`` maps a variant to ``(result, recorded trial)``; the recorded trial has
    ``times_s``, ``grf_N`` and ``name``.
    """
    n = len(per_variant)
    fig, axes = plt.subplots(n, 2, figsize=(11, 3.2 * n), sharex=True, squeeze=False)
    for row, (variant, (r, rec)) in enumerate(per_variant.items()):
        bw = _body_weight_N(r.athlete_mass_kg, gravity_m_per_s2)
        colour = variant_colour(variant)
        for k, name in enumerate(("horizontal", "vertical")):
            ax = axes[row, k]
            ax.plot(r.time_s * 1000, r.grf_N[:, k] / bw, color=colour, label=f"{variant} simulated")
            ax.plot(rec.times_s * 1000, rec.grf_N[:, k] / bw, "k--", label=f"recorded ({rec.name})")
            ax.set_ylabel(f"{name} force (BW)")
            ax.grid(alpha=0.3)
            ax.axhline(0, color="0.8", lw=0.8)
        axes[row, 1].legend(frameon=False, fontsize=8)
        axes[row, 0].set_title(f"{variant}", loc="left", fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel("time (ms)")
    return _save(fig, path)


def plot_dose_response(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Combined F and F1-F4 per variant against the separation scale K (the known-answer
    family), and the determination's objective with its range over the independent
    searches (a vertical bar from the worst search's best to the best's).

    ``rows`` are :func:`anglesim.study.dose.dose_rows`: ``K``, ``variant``, ``F``..``F4``,
    ``determination_F``, ``searches_F_min``, ``searches_F_max``.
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
    return _save(fig, path)


def plot_convergence(histories: Mapping[str, Mapping[str, Sequence[tuple[str, Sequence, int]]]],
                     path: str | Path) -> Path:
    """Each search's best score against the simulations it had run, one panel per stage.

    ``histories`` maps a variant to ``{stage: [(label, history, trials), ...]}`` where
    ``history`` is the search's ``(evaluations, best score)`` improvements and ``trials``
    the simulations per evaluation.
    """
    stages = list(dict.fromkeys(stage for per in histories.values() for stage in per))
    fig, axes = plt.subplots(1, max(1, len(stages)), figsize=(6 * max(1, len(stages)), 4.2), squeeze=False)
    for ax, stage in zip(axes[0], stages):
        for variant, per in histories.items():
            colour = variant_colour(variant)
            for k, (label, history, trials) in enumerate(per.get(stage, [])):
                if not history:
                    continue
                n = np.array([h[0] for h in history], dtype=float) * trials
                best = np.array([h[1] for h in history], dtype=float)
                ax.step(n, best, where="post", color=colour, alpha=0.85, lw=1.2,
                        label=variant if k == 0 else None)
        ax.set_xscale("log")
        ax.set_xlabel("simulations")
        ax.set_ylabel("best score so far (F + penalties)")
        ax.set_title(stage, loc="left", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(frameon=False, fontsize=8)
    return _save(fig, path)


def plot_trial_forces(recorded, results: Mapping[str, SimulationResult], path: str | Path,
                      marks: Mapping[str, float] | None = None, *, gravity_m_per_s2: float) -> Path:
    """One trial's horizontal and vertical ground reaction force (BW, under the model's
    ``gravity_m_per_s2``, m/s^2): recorded dashed,
    each variant's simulation solid, each variant's release (its fitted value) dotted and
    foot-off (all contact points off the ground) dash-dotted in its colour; ``marks``
    (e.g. contact, the lab's release, the true release) as grey vertical lines.

    ``recorded`` has ``times_s``, ``grf_N`` and ``name``.
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharex=True)
    mass = next(iter(results.values())).athlete_mass_kg if results else recorded.athlete_mass_kg
    bw = _body_weight_N(mass, gravity_m_per_s2)
    for k, (ax, name) in enumerate(zip(axes, ("horizontal", "vertical"))):
        ax.plot(recorded.times_s * 1000, recorded.grf_N[:, k] / bw, "k--", label="recorded")
        for variant, r in results.items():
            colour = variant_colour(variant)
            ax.plot(r.time_s * 1000, r.grf_N[:, k] / bw, color=colour, label=f"{variant} simulated")
            if np.isfinite(r.ball_release_time_s):
                ax.axvline(r.ball_release_time_s * 1000, color=colour, ls=":", lw=1)
            off = foot_off_time(r)
            if off is not None:
                ax.axvline(off * 1000, color=colour, ls="-.", lw=1)
        for j, (label, t) in enumerate((marks or {}).items()):
            if t is not None and np.isfinite(t):
                ax.axvline(t * 1000, color=str(0.25 + 0.2 * j), lw=1)
                if k == 1:
                    ax.text(t * 1000, ax.get_ylim()[1] * (0.95 - 0.08 * j), f" {label}", fontsize=7,
                            color=str(0.25 + 0.2 * j))
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(f"{name} force (BW)")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.grid(alpha=0.3)
    axes[1].legend(frameon=False, fontsize=7)
    fig.suptitle(f"{recorded.name}: ground reaction force (dotted: simulated release; dash-dotted: simulated "
                 "foot-off)", fontsize=9)
    return _save(fig, path)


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


def plot_release_velocities(per_trial: Mapping[str, tuple[np.ndarray, Mapping[str, np.ndarray]]],
                            path: str | Path) -> Path:
    """Ball release velocity vectors (m/s, horizontal and vertical in the plane), one panel
    per trial around the arrow heads: recorded black, each variant's simulation in its
    colour.

    ``per_trial`` maps a trial to ``(recorded (2,), {variant: simulated (2,)})``.
    """
    n = max(1, len(per_trial))
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.6), squeeze=False)
    for ax, (trial, (rec, sims)) in zip(axes[0], per_trial.items()):
        vectors = [("recorded", np.asarray(rec, dtype=float), "k")]
        vectors += [(v, np.asarray(s, dtype=float), variant_colour(v)) for v, s in sims.items()]
        for label, vec, colour in vectors:
            if np.all(np.isfinite(vec)):
                ax.annotate("", xy=(vec[0], vec[1]), xytext=(0, 0),
                            arrowprops=dict(arrowstyle="->", color=colour, lw=1.5))
                ax.plot([vec[0]], [vec[1]], "o", ms=3, color=colour,
                        label=f"{label} ({np.hypot(*vec):.1f} m/s)")
        # around the arrow heads, where the vectors differ (the arrows come from the origin)
        finite = [v for _, v, _ in vectors if np.all(np.isfinite(v))]
        centre = finite[0] if finite else np.zeros(2)
        half = max([1.5] + [1.3 * float(np.hypot(*(v - centre))) for v in finite])
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.set_xlabel("forward (m/s)")
        ax.set_ylabel("up (m/s)")
        ax.set_title(trial, loc="left", fontsize=9)
        ax.legend(frameon=False, fontsize=7, loc="lower left")
        ax.grid(alpha=0.3)
    return _save(fig, path)
