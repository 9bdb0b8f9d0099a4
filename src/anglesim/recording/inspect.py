"""``anglesim inspect FILE``: what a recording holds and what the model would get from it.

Prints the points, plates, rates, events, the phase, the ball release velocity and the
spline residual of every drive channel beside its error estimate, as a table (angles in
degrees, lengths in mm) or, with ``--json``, as JSON in SI units (angles in radians)
whose ``events`` hold ``front_foot_contact`` and ``ball_release`` in seconds from the
first frame of the file (null where not found). ``--plot OUT.png`` draws the projected
stick figure at several instants of the phase beside the ground reaction force.

The command itself (its options, printing and exit code) is :mod:`anglesim.cli.inspect`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from anglesim.model.trial import RecordedTrial
from anglesim.recording.body import Body, body_for
from anglesim.recording.c3d import read_c3d
from anglesim.recording.errors import RecordingError
from anglesim.recording.mapping import load_mapping
from anglesim.recording.plane import add_mid_points, bowler_layout, segment_ends
from anglesim.recording.read import RecordingOptions, read_recording, recording_format
from anglesim.recording.series import Recording
from anglesim.recording.trial import (
    given_events,
    ball_release_frame,
    contact_frame,
    hand_length,
    prepare_trial,
)

__all__ = ["format_summary", "inspect_file", "plot_trial"]


def _channel_unit(name: str) -> tuple[str, float]:
    """Printed unit of a channel and the factor from SI to it."""
    if name.startswith(("angle:", "orientation:")) or name == "trunk_orientation":
        return "deg", 180.0 / math.pi
    if name.startswith("length:"):
        return "mm", 1000.0
    return "mm", 1000.0  # com_x, com_y


def _read(path: Path, options: RecordingOptions, problems: list[str]) -> tuple[Recording, bool]:
    """The recording with landmark names, or under its own labels when the mapping does not fit."""
    try:
        return read_recording(path, options), True
    except RecordingError as error:
        if "is absent from the file but mapping" not in error.problem:
            raise
        problems.append(str(error))
        fmt = recording_format(path, options.format)
        if fmt == "c3d":
            return read_c3d(path, vertical_axis=options.vertical_axis), False
        return read_recording(path, replace(options, mapping=None)), False


def _points_summary(recording: Recording) -> dict[str, Any]:
    points = recording.points
    return {
        "rate_hz": points.rate_hz,
        "n_frames": points.n_frames,
        "duration_s": float(points.time_s[-1] - points.time_s[0]) if points.n_frames else 0.0,
        "units": points.units_note,
        "names": points.names,
        "gaps": {name: [list(run) for run in runs] for name, runs in points.gaps().items()},
    }


def _plates_summary(recording: Recording) -> list[dict[str, Any]]:
    return [{"plate": p.plate, "rate_hz": p.rate_hz, "n_samples": p.n_samples,
             "peak_vertical_N": float(np.nanmax(p.vertical_N)) if p.n_samples else None}
            for p in recording.plates]


def _events(recording: Recording, mapped: bool, options: RecordingOptions, body: Body | None,
            problems: list[str]) -> dict[str, float | None]:
    """Contact and release, given or found on their own, so that either shows when the other fails."""
    events: dict[str, float | None] = {"front_foot_contact": None, "ball_release": None}
    event_mapping = load_mapping(options.mapping) if options.mapping is not None else None
    labels = event_mapping.events if event_mapping is not None else {}
    try:
        given, _ = given_events(recording, options, labels, event_mapping.source if event_mapping else None,
                                options.front_foot or "left")
    except (RecordingError, FileNotFoundError) as error:
        problems.append(str(error))
        given = {}
    events.update(given)
    frame = 0
    if events["front_foot_contact"] is None:
        try:
            frame, _ = contact_frame(recording)
            events["front_foot_contact"] = float(recording.points.time_s[frame])
        except RecordingError as error:
            problems.append(str(error))
    else:
        frame = int(np.searchsorted(recording.points.time_s, events["front_foot_contact"] - 1e-9))
    arm = options.bowling_arm or "right"
    wrist = bowler_layout(arm).release_landmark
    if events["ball_release"] is None and mapped and body is not None and "ball" in recording.points:
        try:
            hand = hand_length(body.measurement_file, arm)
            release = ball_release_frame(recording, hand, frame, wrist)
            events["ball_release"] = float(recording.points.time_s[release])
        except RecordingError as error:
            problems.append(str(error))
    return events


def _trial_summary(trial: RecordedTrial) -> dict[str, Any]:
    meta = trial.metadata
    splines = {}
    for name, entry in trial.spline_report.items():
        unit, _ = _channel_unit(name)
        splines[name] = {"error": entry["error"], "residual_rms": entry["residual_rms"],
                         "unit": "rad" if unit == "deg" else "m", "n_samples": entry.get("n_samples")}
    velocity = np.asarray(trial.ball_release_velocity_m_per_s, dtype=float)
    return {
        "phase": {
            "t_start_s": trial.t_start, "t_end_s": trial.t_end, "duration_s": trial.t_end - trial.t_start,
            "contact_frame": meta["contact_frame"], "release_frame": meta["release_frame"],
            "end_frame": meta["end_frame"], "spline_window_frames": list(meta["spline_window_frames"]),
            "n_frames": int(trial.times_s.size),
        },
        "ball_release_velocity_m_per_s": velocity.tolist(),
        "ball_release_speed_m_per_s": float(np.linalg.norm(velocity)),
        "com_velocity_at_release_m_per_s": np.asarray(trial.com_velocity_at_release_m_per_s).tolist(),
        "peak_grf_N": ({"horizontal": float(np.min(trial.grf_N[:, 0])) if np.isfinite(trial.grf_N[:, 0]).all()
                        else None, "vertical": float(np.max(trial.grf_N[:, 1]))}
                       if np.isfinite(trial.grf_N[:, 1]).all() else None),
        "initial_conditions": {
            "com_position_m": list(trial.initial.com_position_m),
            "com_velocity_m_per_s": list(trial.initial.com_velocity_m_per_s),
            "trunk_orientation_rad": trial.initial.trunk_orientation_rad,
            "trunk_angular_velocity_rad_per_s": trial.initial.trunk_angular_velocity_rad_per_s,
        },
        "athlete_mass_kg": trial.athlete_mass_kg,
        "mass_check": meta["mass_check"],
        "plane": meta["plane"],
        "mid_hip_plane_angle_deg": meta["mid_hip_plane_angle_deg"],
        "ground": meta["ground"],
        "body": meta["body"],
        "events_from": meta["events_from"],
        "ball_release_velocity_from": meta["ball_release_velocity_from"],
        "score_components_omitted": meta["score_components_omitted"],
        "segment_lengths_outside_phase": meta.get("segment_lengths_outside_phase", {}),
        "rear_foot": meta.get("rear_foot"),
        "stature_estimate_m": meta["stature_estimate_m"],
        "stature_check": meta["stature_check"],
        "splines": splines,
    }


def inspect_file(
    path: str | PathLike[str],
    *,
    mapping: str | PathLike[str] | None = None,
    measurement_file: str | PathLike[str] | None = None,
    bowling_arm: str | None = None,
    options: RecordingOptions | None = None,
) -> tuple[dict[str, Any], RecordedTrial | None]:
    """Everything ``inspect`` reports about one recording, JSON-ready, and the trial if it could be prepared.

    Parameters
    ----------
    path : path or ``reference:N``
        A C3D, TRC or CSV recording.
    mapping, measurement_file, bowling_arm
        Shorthands for the same fields of ``options``.
    options : RecordingOptions, optional
        Everything a user may say about the recording.

    Returns
    -------
    (dict, RecordedTrial or None)
        The summary (SI units; ``events`` in s on the recording's time base, None where
        not found; ``problems``: the messages of what could not be done) and the
        RecordedTrial, None when :func:`~anglesim.recording.trial.prepare_trial` refused it.
    """
    from anglesim.recording.trial import trial_path

    options = options or RecordingOptions()
    changes = {k: str(v) if k != "bowling_arm" else v for k, v in
               (("mapping", mapping), ("measurements", measurement_file), ("bowling_arm", bowling_arm)) if v is not None}
    options = replace(options, **changes)
    path = trial_path(path)
    problems: list[str] = []
    recording, mapped = _read(path, options, problems)
    try:
        body: Body | None = body_for(options.measurements, options.mass_kg, options.height_m)
    except (FileNotFoundError, RecordingError) as error:
        problems.append(str(error))
        body = None
    summary: dict[str, Any] = {
        "file": str(path),
        "points": _points_summary(recording),
        "mapped": mapped,
        "plates": _plates_summary(recording),
        "vertical_axis": "xyz"[recording.vertical_axis],
        "vertical_axis_source": recording.vertical_axis_source,
        "subject": {"mass_kg": recording.mass_kg, "height_m": recording.height_m},
        "file_events": {name: list(times) for name, times in recording.events.items()},
        "events": _events(recording, mapped, options, body, problems),
    }
    trial = None
    if mapped and body is not None:
        problems.clear()  # prepare_trial says what stops it, once
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                trial = prepare_trial(recording, options=options)
            except (RecordingError, FileNotFoundError) as error:
                problems.append(str(error))
        summary["warnings"] = [str(w.message) for w in caught]
    if trial is not None:
        summary.update(_trial_summary(trial))
    summary["problems"] = problems
    return summary, trial


def _row(cells: Sequence[str], widths: Sequence[int]) -> str:
    return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    return [_row(header, widths), _row(["-" * w for w in widths], widths)] + [_row(r, widths) for r in rows]


def _time(value: float | None) -> str:
    return "not found" if value is None else f"{value:.4f} s"


def format_summary(summary: dict[str, Any]) -> str:
    """The summary of :func:`inspect_file` as a readable text table (degrees, mm)."""
    p = summary["points"]
    out = [f"file        {summary['file']}",
           f"points      {len(p['names'])} at {p['rate_hz']:g} Hz, {p['n_frames']} frames ({p['duration_s']:.3f} s); "
           f"{p['units'] or 'units as written'}",
           f"            {', '.join(p['names'])}"]
    if p["gaps"]:
        out.append("gaps        " + "; ".join(f"{n} frames {', '.join(f'{a}-{b}' for a, b in runs)}"
                                             for n, runs in p["gaps"].items()))
    if summary["plates"]:
        out.append("plates      " + "; ".join(f"plate {pl['plate']} at {pl['rate_hz']:g} Hz, peak vertical "
                                             f"{pl['peak_vertical_N']:.0f} N" for pl in summary["plates"]))
    else:
        out.append("plates      none")
    out.append(f"vertical    {summary['vertical_axis']} ({summary['vertical_axis_source']})")
    subject = summary["subject"]
    if subject["mass_kg"] is None and subject["height_m"] is None:
        out.append("subject     not stated in the file (no PROCESSING:Bodymass, Height); the body used: see 'body'")
    else:
        mass = "not stated" if subject["mass_kg"] is None else f"{subject['mass_kg']:.1f} kg"
        height = "not stated" if subject["height_m"] is None else f"{subject['height_m']:.3f} m"
        out.append(f"subject     {mass}, {height} (the file's PROCESSING)")
    if summary["file_events"]:
        out.append("file events " + "; ".join(f"{n} {', '.join(f'{t:.4f}' for t in ts)} s"
                                             for n, ts in summary["file_events"].items()))
    ev = summary["events"]
    out.append(f"events      front-foot contact {_time(ev['front_foot_contact'])}, "
               f"ball release {_time(ev['ball_release'])}")
    if "phase" in summary:
        ph = summary["phase"]
        out.append(f"phase       {ph['t_start_s']:.4f}-{ph['t_end_s']:.4f} s ({1000 * ph['duration_s']:.1f} ms, "
                   f"frames {ph['contact_frame']}-{ph['end_frame']}, release frame {ph['release_frame']}); "
                   f"splines over frames {ph['spline_window_frames'][0]}-{ph['spline_window_frames'][1]}")
        v = summary["ball_release_velocity_m_per_s"]
        out.append(f"ball        release velocity ({v[0]:.2f}, {v[1]:.2f}) m/s, speed "
                   f"{summary['ball_release_speed_m_per_s']:.2f} m/s")
        ic = summary["initial_conditions"]
        out.append(f"initial     mass centre ({ic['com_position_m'][0]:.3f}, {ic['com_position_m'][1]:.3f}) m, "
                   f"({ic['com_velocity_m_per_s'][0]:.2f}, {ic['com_velocity_m_per_s'][1]:.2f}) m/s; trunk "
                   f"{math.degrees(ic['trunk_orientation_rad']):.1f} deg, "
                   f"{math.degrees(ic['trunk_angular_velocity_rad_per_s']):.0f} deg/s")
        peak = summary["peak_grf_N"]
        if peak is None:
            out.append("force       none recorded (F1 left out of the score)")
        elif peak["horizontal"] is None:
            out.append(f"force       peak vertical {peak['vertical']:.0f} N; horizontal not recorded (F1 on the "
                       "vertical force alone)")
        else:
            out.append(f"force       peak vertical {peak['vertical']:.0f} N, peak braking {peak['horizontal']:.0f} N")
        plane = summary["plane"]
        angles = plane["forward_angle_to_lab_axes_deg"]
        out.append(f"plane       from the {plane['from'].removeprefix('horizontal displacement of the ')}; forward "
                   f"({', '.join(f'{v:.3f}' for v in plane['forward'])}), at "
                   + ", ".join(f"{a:.1f} deg to {k}" for k, a in angles.items())
                   + ("" if summary["mid_hip_plane_angle_deg"] is None else
                      f"; the mid-hip's path is {summary['mid_hip_plane_angle_deg']:.1f} deg from it"))
        ground = summary["ground"]
        out.append(f"ground      {ground['height_m']:.3f} m on {summary['vertical_axis']} ({ground['from']}); "
                   f"lowest contact point {1000 * ground['first_sample_penetration_m']:.0f} mm below it at contact"
                   if ground["first_sample_penetration_m"] else
                   f"ground      {ground['height_m']:.3f} m on {summary['vertical_axis']} ({ground['from']})")
        out.append("events from " + "; ".join(f"{k}: {v}" for k, v in summary["events_from"].items()))
        out.append(f"ball from   {summary['ball_release_velocity_from']}")
        out.append(f"body        {summary['body']['note']}")
        stature = summary.get("stature_estimate_m")
        out.append(f"stature     {stature:.2f} m from the landmarks ({summary['stature_check']})" if stature is not None
                   else f"stature     check {summary.get('stature_check', 'not made')}")
        if summary["score_components_omitted"]:
            out.append(f"score       left out (this recording cannot give them): "
                       f"{', '.join(summary['score_components_omitted'])}")
        changes = summary.get("segment_lengths_outside_phase") or {}
        if changes:
            out.append("segments    outside the scored phase (not used, not refused): " + "; ".join(
                f"{name} {100 * c['largest_change']:.0f} % off its phase median at frame {c['frame']}"
                for name, c in changes.items()))
        rear = (summary.get("rear_foot") or {}).get("plates") or []
        if rear:
            out.append("rear foot   " + "; ".join(f"plate {p['plate']} {p['vertical_N']:.0f} N ({p['bw']:.2f} BW)"
                                                  for p in rear) + " at front-foot contact")
        check = summary["mass_check"]
        out.append(f"athlete     {summary['athlete_mass_kg']:.2f} kg (Yeadon segments); file mass: {check['status']}")
        rows = []
        for name, entry in summary["splines"].items():
            unit, factor = _channel_unit(name)
            ratio = entry["residual_rms"] / entry["error"] if entry["error"] > 0 else float("nan")
            rows.append([name, unit, f"{factor * entry['error']:.3f}", f"{factor * entry['residual_rms']:.3f}",
                         f"{ratio:.2f}"])
        out += ["", "quintic splines (residual RMS beside the error estimate)"]
        out += _table(["channel", "unit", "error", "residual", "ratio"], rows)
    for text in summary.get("warnings", []):
        out.append(f"warning     {text}")
    for text in summary["problems"]:
        out.append(f"problem     {text}")
    return "\n".join(out)


def _bones(trial: RecordedTrial) -> list[tuple[str, str]]:
    """The lines of the stick figure: the model's segments and massless segments, by their landmarks."""
    layout = trial.metadata.get("landmark_layout")
    if layout is None:  # a trial prepared before layouts were recorded: the bowler's
        segments = segment_ends(str(trial.metadata.get("bowling_arm", "right")))
        return list(segments.values()) + [("right_hip", "left_hip"), ("right_shoulder", "left_shoulder")]
    return [tuple(ends) for ends in layout["segments"].values()] + [tuple(e) for e in layout["massless"].values()]


def plot_trial(trial: RecordedTrial, path: str | PathLike[str], instants: int = 6) -> Path:
    """Projected stick figure at several instants of the phase, beside the ground reaction force.

    Parameters
    ----------
    trial : RecordedTrial
    path : path
        PNG file to write.
    instants : int
        Number of figures drawn, evenly spread from contact to the end of the phase.
    """
    import matplotlib.pyplot as plt  # the backend is the user's: the command line picks Agg

    path = Path(path)
    points = add_mid_points(trial.projected_points)
    frames = np.unique(np.linspace(0, trial.times_s.size - 1, instants).round().astype(int))
    colours = plt.cm.viridis(np.linspace(0, 0.9, frames.size))
    fig, (ax, fx) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.2, 1]})
    for k, colour in zip(frames, colours):
        label = f"{1000 * (trial.times_s[k] - trial.t_start):.0f} ms"
        for a, b in _bones(trial):
            if a in points and b in points:
                ax.plot([points[a][k, 0], points[b][k, 0]], [points[a][k, 1], points[b][k, 1]], color=colour, lw=1.5,
                        label=label)
                label = None
        if "ball" in points and np.all(np.isfinite(points["ball"][k])):
            ax.plot(*points["ball"][k], "o", color=colour, ms=4)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("X forward (m)")
    ax.set_ylabel("Y up (m)")
    ax.set_title(f"{trial.name}: projected joint centres (ball: dots)")
    ax.legend(title="from contact", fontsize=8, loc="best")
    ms = 1000 * (trial.times_s - trial.t_start)
    fx.plot(ms, trial.grf_N[:, 1], label="vertical")
    fx.plot(ms, trial.grf_N[:, 0], label="horizontal (forward)")
    fx.axvline(1000 * (trial.ball_release_time_s - trial.t_start), color="0.4", ls="--", lw=0.8, label="ball release")
    fx.set_xlabel("time from front-foot contact (ms)")
    fx.set_ylabel("ground reaction force (N)")
    fx.legend()
    fx.set_title("recorded ground reaction force")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
