"""The figures a coach looks at after a technique optimisation: the matched and optimised
deliveries side by side as stick figures over the recording, the torque-driven joints'
angles, the generators' activations and the ground reaction force, matched against
optimised. Degrees, milliseconds and body weights here only."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from anglesim.files import atomic_path

#: The deliveries' colours: recorded black, matched and optimised.
COLOURS = {"recorded": "k", "matched": "#1b9e77", "optimised": "#d95f02"}


def _save(fig, path: str | Path) -> Path:  # noqa: ANN001
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def plot_joint_angles(time_s: np.ndarray, angles_rad: Mapping[str, Mapping[str, np.ndarray]], path: str | Path,
                      ranges_rad: Mapping[str, tuple[float, float]] | None = None) -> Path:
    """Each torque-driven joint's angle (deg) against time (ms): ``angles_rad`` maps a
    delivery (recorded, matched, optimised) to joint -> (n,) angles; the anatomical range,
    where the model names one, is shaded."""
    joints = list(next(iter(angles_rad.values())))
    cols = min(3, len(joints))
    rows = -(-len(joints) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False, sharex=True)
    for ax, joint in zip(axes.flat, joints):
        for label, angles in angles_rad.items():
            ax.plot(time_s * 1e3, np.degrees(angles[joint]), color=COLOURS.get(label), ls="--" if label == "recorded" else "-",
                    label=label)
        if ranges_rad and joint in ranges_rad:
            lo, hi = np.degrees(ranges_rad[joint])
            ax.axhspan(lo, hi, color="0.92", zorder=0)
        ax.set_title(joint, fontsize=9)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("angle (deg)")
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(joints):]:
        ax.axis("off")
    axes.flat[0].legend(frameon=False, fontsize=7)
    return _save(fig, path)


def plot_activations(time_s: np.ndarray, levels: Mapping[str, Mapping[str, np.ndarray]], path: str | Path) -> Path:
    """Each generator's activation (0-1) against time (ms): ``levels`` maps a delivery
    (matched, optimised) to generator -> (n,) levels."""
    generators = list(next(iter(levels.values())))
    joints = list(dict.fromkeys(g.rsplit(".", 1)[0] for g in generators))
    fig, axes = plt.subplots(1, len(joints), figsize=(3.6 * len(joints), 3.0), squeeze=False, sharey=True)
    for ax, joint in zip(axes[0], joints):
        for label, per in levels.items():
            for g, a in per.items():
                if g.rsplit(".", 1)[0] == joint:
                    ext = g.endswith("extensor")
                    ax.plot(time_s * 1e3, a, color=COLOURS.get(label), ls="-" if ext else ":",
                            label=f"{label} {'extensor' if ext else 'flexor'}")
        ax.set_title(joint, fontsize=9)
        ax.set_xlabel("time (ms)")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("activation")
    axes[0, 0].legend(frameon=False, fontsize=7)
    return _save(fig, path)


def plot_ground_force(series: Mapping[str, tuple[np.ndarray, np.ndarray]], body_weight_N: float,
                      path: str | Path) -> Path:
    """Horizontal and vertical ground reaction force (BW) against time (ms): ``series``
    maps a delivery to ``(time_s, grf_N (n, 2))``."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("horizontal", "vertical"))):
        for label, (t, f) in series.items():
            ax.plot(t * 1e3, f[:, k] / body_weight_N, color=COLOURS.get(label), ls="--" if label == "recorded" else "-",
                    label=label)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(f"{name} force (BW)")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.grid(alpha=0.3)
    axes[1].legend(frameon=False, fontsize=8)
    return _save(fig, path)


def animate_side_by_side(deliveries: Sequence[tuple[str, Mapping[str, tuple[np.ndarray, np.ndarray]], object]],
                         recorded: Mapping[str, np.ndarray] | None, path: str | Path, fps: int = 15) -> Path:
    """A GIF of the deliveries side by side, each a stick figure over the recording's
    joint centres (grey dots): ``deliveries`` holds ``(label, stick figure, result)``, the
    figure segment -> (proximal, distal) positions (n, 2) each, m."""
    figures = list(deliveries)
    xs = np.concatenate([np.concatenate([a[:, 0], b[:, 0]]) for _, lines, _ in figures for a, b in lines.values()])
    ys = np.concatenate([np.concatenate([a[:, 1], b[:, 1]]) for _, lines, _ in figures for a, b in lines.values()])
    fig, axes = plt.subplots(1, len(figures), figsize=(5 * len(figures), 5), squeeze=False)
    artists = []
    for ax, (label, lines, r) in zip(axes[0], figures):
        ax.set_xlim(np.nanmin(xs) - 0.3, np.nanmax(xs) + 0.3)
        ax.set_ylim(min(-0.05, np.nanmin(ys) - 0.1), np.nanmax(ys) + 0.3)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.5")
        ax.set_title(label)
        segs = {n: ax.plot([], [], "-", lw=2.5, color=COLOURS.get(label, "tab:blue"))[0] for n in lines}
        ball, = ax.plot([], [], "o", color="tab:red", ms=5)
        dots, = ax.plot([], [], ".", color="0.6", ms=6)
        text = ax.text(0.02, 0.95, "", transform=ax.transAxes)
        artists.append((lines, r, segs, ball, dots, text))
    n = min(r.time_s.size for _, _, r in figures)

    def draw(i: int):
        out = []
        for lines, r, segs, ball, dots, text in artists:
            for name, (a, b) in lines.items():
                segs[name].set_data([a[i, 0], b[i, 0]], [a[i, 1], b[i, 1]])
            ball.set_data([r.ball_position_m[i, 0]], [r.ball_position_m[i, 1]])
            if recorded:
                pts = np.array([p[min(i, len(p) - 1)] for p in recorded.values()])
                dots.set_data(pts[:, 0], pts[:, 1])
            text.set_text(f"t = {r.time_s[i] * 1e3:.0f} ms")
            out += [*segs.values(), ball, dots, text]
        return out

    anim = FuncAnimation(fig, draw, frames=range(n), blit=True)
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            anim.save(tmp, writer=PillowWriter(fps=fps))
    finally:
        plt.close(fig)
    return path
