"""What a recording's plates say beyond the front foot's force: the rear foot's load at
contact (a second plate), and which force components a partial force file gives.

The model has one foot on the ground, the front foot, and F1 compares its force with the
plates' total. Where a second plate carries the rear foot at front-foot contact, that
load is part of the recorded total the model's front foot cannot give; it is reported
(``rear_foot`` in the trial's metadata), never subtracted.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from anglesim.model.description import ModelDescription

from .errors import RecordingError
from .events import CONTACT_THRESHOLD_N
from .plane import Layout
from .series import ForceSeries, Recording, find_gaps

__all__ = ["F1_HORIZONTAL", "check_force_gaps", "force_components", "rear_foot_load"]

#: The score's name of F1's horizontal half (:data:`anglesim.score.score.F1_HORIZONTAL`,
#: which the recording side may not import).
F1_HORIZONTAL = "F1 horizontal"


def rear_foot_load(recording: Recording, model: ModelDescription, contact_frame: int,
                   front_foot: str) -> dict[str, Any]:
    """The vertical load (N, BW) of each plate but the front foot's at front-foot contact.

    The front foot's plate is the loaded one whose centre of pressure is nearest the front
    foot's landmarks (the model's contact segments' ends) at contact; every other plate
    loaded above 25 N then carries the rear foot. JSON-ready; ``plates`` empty with one
    plate or none.
    """
    from anglesim.model.handedness import swap_sides

    plates = recording.plates
    if len(plates) < 2:
        return {"plates": [], "note": f"{len(plates)} plate(s): no rear-foot plate"}
    points = recording.points
    t = float(points.time_s[contact_frame])
    up_axis = recording.vertical_axis
    weight = model.athlete_mass_kg * model.gravity_m_per_s2
    names = [n for n in Layout.from_model(model).front_foot_landmarks if n in points]
    if not names:
        return {"plates": [], "note": "no front-foot landmark to tell the plates apart"}
    foot = np.mean([np.asarray(points[n][contact_frame]) for n in names], axis=0)
    loads = []
    for plate in plates:
        sample = plate.resample([t])
        vertical = float(sample.vertical_N[0])
        cop = sample.cop_m[0].copy()
        cop[up_axis] = foot[up_axis]
        loads.append((plate.plate, vertical, float(np.linalg.norm(cop - foot)) if np.all(np.isfinite(cop)) else np.inf))
    loaded = [x for x in loads if x[1] > CONTACT_THRESHOLD_N]
    front = min(loaded, key=lambda x: x[2])[0] if loaded else None
    rear = [{"plate": k, "vertical_N": v, "bw": v / weight} for k, v, _ in loads if k != front]
    other = swap_sides(front_foot) if front_foot in ("left", "right") else "other"
    return {"plates": rear, "front_foot_plate": front, "time_s": t,
            "note": f"the {other} (rear) foot's load at front-foot contact; part of the recorded total F1 compares, "
                    "which the model's front foot alone cannot give"}


def force_components(recording: Recording) -> dict[str, bool]:
    """Which components of the plates' total the recording gives: ``horizontal``,
    ``vertical`` (a partial force file leaves the others NaN throughout)."""
    if not recording.plates:
        return {"horizontal": False, "vertical": False}
    force = np.sum([np.asarray(p.force_N) for p in recording.plates], axis=0)
    axis = recording.vertical_axis
    horizontal = [i for i in range(3) if i != axis]
    return {"horizontal": bool(np.isfinite(force[:, horizontal]).any()),
            "vertical": bool(np.isfinite(force[:, axis]).any())}


def check_force_gaps(total: ForceSeries, t_start: float, t_end: float) -> None:
    """Refuse a gap (NaN) inside the simulated phase in a force component the file records
    (one with any finite sample): a component not recorded at all is left out of F1, a
    component with a hole is not silently dropped.

    Raises
    ------
    RecordingError
        Naming the forces file, the component and the samples of the gap.
    """
    window = total.window(t_start, t_end)
    for j, axis in enumerate("xyz"):
        if not np.isfinite(total.force_N[:, j]).any():
            continue
        gaps = find_gaps(window.force_N[:, j])
        if gaps:
            a, b = gaps[0]
            raise RecordingError(total.source, f"{total.name} force {axis}", (window.first_index + a, window.first_index + b),
                                 "has a gap inside the simulated phase", rate_hz=total.rate_hz,
                                 context="F1 needs every recorded component there; a component not recorded at all "
                                         "is left out instead")
