"""A simulation's result as files: ``timeseries.csv`` and ``summary.json``.

Columns and keys carry their units; angles are in degrees here (and only here and in
plots), everything else SI. Files are written to a temporary name and renamed, so that a
crash never leaves a half-written file that looks whole.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from anglesim.files import atomic_write_text
from anglesim.simulation.mechanics import joint_loads, released_speed, segment_angles_deg
from anglesim.simulation.simulate import SimulationResult, Simulator
from anglesim.simulation.torque import TorqueSimulationResult


def timeseries_columns(sim: Simulator, result: SimulationResult) -> dict[str, np.ndarray]:
    """The time histories of a result as named columns with units in the names."""
    cols: dict[str, np.ndarray] = {
        "time_s": result.time_s,
        "com_x_m": result.com_position_m[:, 0],
        "com_y_m": result.com_position_m[:, 1],
        "com_vx_m_per_s": result.com_velocity_m_per_s[:, 0],
        "com_vy_m_per_s": result.com_velocity_m_per_s[:, 1],
        "trunk_orientation_deg": np.degrees(result.trunk_orientation_rad),
        "trunk_angular_velocity_deg_per_s": np.degrees(result.trunk_angular_velocity_rad_per_s),
        "grf_x_N": result.grf_N[:, 0],
        "grf_y_N": result.grf_N[:, 1],
        "ball_x_m": result.ball_position_m[:, 0],
        "ball_y_m": result.ball_position_m[:, 1],
        "ball_vx_m_per_s": result.ball_velocity_m_per_s[:, 0],
        "ball_vy_m_per_s": result.ball_velocity_m_per_s[:, 1],
        "ball_seat_x_m": result.ball_seat_position_m[:, 0],
        "ball_seat_y_m": result.ball_seat_position_m[:, 1],
        "ball_seat_vx_m_per_s": result.ball_seat_velocity_m_per_s[:, 0],
        "ball_seat_vy_m_per_s": result.ball_seat_velocity_m_per_s[:, 1],
        "ball_hand_force_x_N": result.ball_force_N[:, 0],
        "ball_hand_force_y_N": result.ball_force_N[:, 1],
    }
    for name, f in result.contact_grf_N.items():
        cols[f"grf_{name}_x_N"] = f[:, 0]
        cols[f"grf_{name}_y_N"] = f[:, 1]
    for name, d in result.contact_displacement_m.items():
        cols[f"{name}_slide_m"] = np.where(np.isfinite(d[:, 0]), d[:, 0], np.nan)
        cols[f"{name}_compression_m"] = np.where(result.in_contact[name], d[:, 1], 0.0)
        cols[f"{name}_in_contact"] = result.in_contact[name].astype(int)
    for name, d in result.wobbling_displacement_m.items():
        cols[f"{name}_displacement_x_m"] = d[:, 0]
        cols[f"{name}_displacement_y_m"] = d[:, 1]
    if isinstance(result, TorqueSimulationResult):
        cols.update(torque_columns(result))
        return cols
    for name, angle in segment_angles_deg(sim, result).items():
        cols[f"{name}_orientation_deg"] = angle
    if result.success:
        loads = joint_loads(sim, result)
        for joint in sim.model.joints:
            cols[f"{joint.name}_moment_Nm"] = loads.moment_Nm[joint.name]
    return cols


def torque_columns(result: TorqueSimulationResult) -> dict[str, np.ndarray]:
    """A torque-driven run's own columns: each torque-driven joint's angle, angular velocity
    and torque, each generator's activation and share of its maximum, the work done."""
    cols: dict[str, np.ndarray] = {}
    for j, q in result.joint_angle_rad.items():
        cols[f"{j}_angle_deg"] = np.degrees(q)
        cols[f"{j}_angular_velocity_deg_per_s"] = np.degrees(result.joint_angular_velocity_rad_per_s[j])
        cols[f"{j}_torque_Nm"] = result.joint_torque_Nm[j]
    for g, a in result.activation.items():
        cols[f"{g}_activation"] = a
        cols[f"{g}_share_of_Tmax"] = result.generator_share[g]
    for name, w in result.work_J.items():
        cols[f"work_{name}_J"] = w
    return cols


def timeseries_csv(sim: Simulator, result: SimulationResult) -> str:
    """The CSV text of :func:`timeseries_columns` (NaN written as empty cells)."""
    cols = timeseries_columns(sim, result)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for row in zip(*cols.values()):
        w.writerow(["" if not math.isfinite(float(v)) else f"{float(v):.9g}" for v in row])
    return buf.getvalue()


def summary(sim: Simulator, result: SimulationResult, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The key figures of a result (SPEC §4), JSON-ready, units in the keys."""
    g = sim.model.gravity_m_per_s2
    bw = result.athlete_mass_kg * g
    fy = result.grf_N[:, 1]
    fx = result.grf_N[:, 0]
    finite = np.isfinite(fy)

    def at_peak(values: np.ndarray, pick) -> tuple[float | None, float | None]:
        if not finite.any():
            return None, None
        i = int(pick(values))
        return float(values[i]), float(result.time_s[i])

    peak_fy, t_fy = at_peak(fy, np.nanargmax)
    peak_brake, t_brake = at_peak(fx, np.nanargmin)
    rv = result.ball_release_velocity_m_per_s
    out: dict[str, Any] = {
        "variant": result.variant,
        "model": sim.model.name,
        "success": result.success,
        "message": result.message,
        "notes": list(result.notes),
        "athlete_mass_kg": result.athlete_mass_kg,
        "ball_mass_kg": result.ball_mass_kg,
        "t_start_s": float(result.time_s[0]),
        "t_end_s": float(result.time_s[-1]),
        "output_interval_s": sim.output_interval_s,
        "step_s": result.step_s,
        "n_steps": result.n_steps,
        "ball_release_time_s": None if not math.isfinite(result.ball_release_time_s) else result.ball_release_time_s,
        "ball_release_velocity_m_per_s": [None if not math.isfinite(v) else float(v) for v in rv],
        "ball_release_speed_m_per_s": None if not np.all(np.isfinite(rv)) else released_speed(rv),
        "peak_vertical_grf_N": peak_fy,
        "peak_vertical_grf_body_weights": None if peak_fy is None else peak_fy / bw,
        "peak_vertical_grf_time_s": t_fy,
        "peak_braking_grf_N": peak_brake,
        "peak_braking_grf_body_weights": None if peak_brake is None else peak_brake / bw,
        "peak_braking_grf_time_s": t_brake,
        "touch_down_time_s": {k: (None if not math.isfinite(v) else v) for k, v in result.touch_down_time_s.items()},
        "contact_starts": result.contact_starts,
        "max_compression_m": {k: float(np.nanmax(np.where(result.in_contact[k], -d[:, 1], 0.0)))
                              for k, d in result.contact_displacement_m.items()},
        "max_slide_m": {k: (float(np.nanmax(np.abs(d[:, 0]))) if np.isfinite(d[:, 0]).any() else None)
                        for k, d in result.contact_displacement_m.items()},
        "max_wobbling_displacement_m": {k: float(np.nanmax(np.linalg.norm(d, axis=1)))
                                        for k, d in result.wobbling_displacement_m.items()},
    }
    if extra:
        out.update(extra)
    return out


def write_result(sim: Simulator, result: SimulationResult, folder: str | Path,
                 extra: Mapping[str, Any] | None = None) -> dict[str, Path]:
    """Write ``timeseries.csv`` and ``summary.json`` into ``folder``; return their paths."""
    folder = Path(folder)
    paths = {"timeseries": folder / "timeseries.csv", "summary": folder / "summary.json"}
    atomic_write_text(paths["timeseries"], timeseries_csv(sim, result))
    atomic_write_text(paths["summary"], json.dumps(summary(sim, result, extra), indent=2) + "\n")
    return paths
