"""Pictures of the reference bowler for docs/reference-bowler.md (matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

SEGMENTS = [("LTOE", "LMTP"), ("LMTP", "LAJC"), ("LAJC", "LKJC"), ("LKJC", "LHJC"),
            ("RTOE", "RMTP"), ("RMTP", "RAJC"), ("RAJC", "RKJC"), ("RKJC", "RHJC"),
            ("LHJC", "RHJC"), ("LSJC", "RSJC"), ("LSJC", "LEJC"), ("LEJC", "LWJC"), ("LWJC", "LHND"),
            ("RSJC", "REJC"), ("REJC", "RWJC"), ("RWJC", "RHND")]


def _read(path: Path) -> dict:
    import ezc3d

    c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    p = c["parameters"]
    rate = float(p["POINT"]["RATE"]["value"][0])
    pts = c["data"]["points"][:3] / 1000.0
    mk = {lab: pts[:, i, :].T for i, lab in enumerate(p["POINT"]["LABELS"]["value"])}
    grf = c["data"]["platform"][0]["force"].T  # the reaction on the foot
    arate = float(p["ANALOG"]["RATE"]["value"][0])
    times = np.asarray(p["EVENT"]["TIMES"]["value"])
    ev = dict(zip(p["EVENT"]["LABELS"]["value"], times[0] * 60 + times[1]))
    return {"mk": mk, "t": np.arange(pts.shape[2]) / rate, "grf": grf,
            "ta": np.arange(grf.shape[0]) / arate, "ev": ev,
            "mass": float(p["PROCESSING"]["Bodymass"]["value"][0])}


def _mid(mk: dict, a: str, b: str) -> np.ndarray:
    return 0.5 * (mk[a] + mk[b])


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def make_figures(data_dir: str | Path, out_dir: str | Path) -> list[Path]:
    """Write stick figures (side and top views), forces and separations as PNGs.

    Returns the paths written.
    """
    import matplotlib.pyplot as plt  # the backend is the user's (MPLBACKEND=Agg where there is no display)

    data_dir, out_dir = Path(data_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = sorted(data_dir.glob("bowl_*.c3d"))
    trials = [_read(f) for f in files]
    written = []

    tr = trials[0]
    mk = tr["mk"]
    ffc, rel = tr["ev"]["Front Foot Contact"], tr["ev"]["Ball Release"]
    frames = [int(round(x * 300)) for x in np.linspace(ffc, rel, 5)]
    fig, axes = plt.subplots(2, 1, figsize=(9, 7.5))
    for ax, (i, j), title in ((axes[0], (0, 2), "side view (x-z)"), (axes[1], (0, 1), "from above (x-y)")):
        for n, k in enumerate(frames):
            col = plt.cm.viridis(n / (len(frames) - 1))
            for a, b in SEGMENTS:
                ax.plot([mk[a][k, i], mk[b][k, i]], [mk[a][k, j], mk[b][k, j]], color=col, lw=1.6)
            neck = _mid(mk, "LSJC", "RSJC")[k]
            pel = _mid(mk, "LHJC", "RHJC")[k]
            ax.plot([pel[i], neck[i], mk["HEADTOP"][k, i]], [pel[j], neck[j], mk["HEADTOP"][k, j]],
                    color=col, lw=2.2)
            ax.plot(mk["BALL"][k, i], mk["BALL"][k, j], "o", color="red", ms=4)
            ax.plot(mk["LHJC"][k, i], mk["LHJC"][k, j], "s", color=col, ms=4)
            ax.plot(mk["LSJC"][k, i], mk["LSJC"][k, j], "^", color=col, ms=5)
        ax.set_aspect("equal")
        ax.set_title(f"{files[0].stem}: {title}, FFC (dark) to release (light) in 5 frames; "
                     "squares: left hip, triangles: left shoulder", fontsize=9)
        ax.set_xlabel("x (m, run-up direction)")
        ax.set_ylabel("z (m)" if j == 2 else "y (m)")
        ax.grid(alpha=0.3)
    written.append(_save(plt, fig, out_dir / "stick_figures.png"))

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for f, tr in zip(files, trials):
        bw = tr["mass"] * 9.81
        x = (tr["ta"] - tr["ev"]["Front Foot Contact"]) * 1000
        ax[0].plot(x, tr["grf"][:, 2] / bw, lw=1, label=f.stem)
        ax[1].plot(x, -tr["grf"][:, 0] / bw, lw=1)
        for a in ax:
            a.axvline((tr["ev"]["Ball Release"] - tr["ev"]["Front Foot Contact"]) * 1000, color="0.7", lw=0.6)
    ax[0].set_title("vertical GRF (BW)")
    ax[1].set_title("braking GRF, -Fx (BW)")
    for a in ax:
        a.set_xlabel("time after FFC (ms); grey: ball release")
        a.set_xlim(-30, 160)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    written.append(_save(plt, fig, out_dir / "forces.png"))

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for f, tr in zip(files, trials):
        x = (tr["t"] - tr["ev"]["Front Foot Contact"]) * 1000
        for a, (l, r) in zip(ax, (("LHJC", "RHJC"), ("LSJC", "RSJC"))):
            d = tr["mk"][l] - tr["mk"][r]
            a.plot(x, np.hypot(d[:, 0], d[:, 2]) * 100, lw=1, label=f.stem)
    ax[0].set_title("projected hip separation (x-z plane, cm)")
    ax[1].set_title("projected shoulder separation (x-z plane, cm)")
    for a in ax:
        a.axvline(0, color="0.5", lw=0.6)
        a.set_xlabel("time after FFC (ms)")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    written.append(_save(plt, fig, out_dir / "separations.png"))
    return written


def realism_table(data_dir: str | Path) -> str:
    """Markdown table of the screen figures of a set's trials (from its manifest.json)."""
    import json

    man = json.loads((Path(data_dir) / "manifest.json").read_text())
    cols = ["trial", "peak Fz (BW) @ ms", "peak braking (BW) @ ms", "Fz at release (BW)",
            "least Fz, contact to release (N)", "CoM vz at release (m/s)", "second braking hump (BW)",
            "knee extension while loaded (deg)", "rule lag contact / release (ms)", "ball (m/s)",
            "free moment (N m)", "contact to release (ms)", "hip / shoulder sep. change (cm)"]
    rows = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for t in man["trials"]:
        m = t["metrics"]
        rows.append(
            f"| {t['name']} | {m['peak_vertical_bw']:.2f} @ {1000 * m['peak_vertical_time']:.0f} "
            f"| {m['peak_braking_bw']:.2f} @ {1000 * m['peak_braking_time']:.0f} | {m['fz_release_bw']:.2f} "
            f"| {m['fz_min_phase']:.0f} | {m['com_vz_release']:+.3f} | {m['braking_second_hump_bw']:.2f} "
            f"| {m['knee_extension_loaded']:.1f} "
            f"| {1000 * m['ffc_event_lag']:.1f} / {1000 * m['release_event_lag']:.1f} | {m['release_speed']:.1f} "
            f"| {m['free_moment_max']:.0f} | {1000 * m['ffc_to_release']:.0f} "
            f"| {100 * m['hip_sep_change']:.1f} / {100 * m['shoulder_sep_change']:.1f} |")
    return "\n".join(rows) + "\n"
