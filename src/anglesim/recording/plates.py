"""What a recording's plates say beyond the front foot's force: the plate it lands on, the
rear foot's load at contact (a second plate), and gaps in a partial force file.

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
from .series import ForceSeries, Recording, find_gaps

__all__ = ["F1_HORIZONTAL", "check_force_gaps", "landing_plate", "rear_foot_load"]

#: The score's name of F1's horizontal half (:data:`anglesim.score.score.F1_HORIZONTAL`,
#: which the recording side may not import).
F1_HORIZONTAL = "F1 horizontal"


#: Frames after contact over which the landing plate's load rises.
_LANDING_FRAMES = 5


def landing_plate(recording: Recording, contact_frame: int) -> ForceSeries:
    """The plate the front foot lands on: the one whose vertical force rises most from the
    frame before contact to a few frames after (a rear-foot plate is loaded already, or
    unloading); the only plate when there is one."""
    plates = recording.plates
    if len(plates) == 1:
        return plates[0]
    times = recording.points.time_s
    before = float(times[max(contact_frame - 1, 0)])
    after = float(times[min(contact_frame + _LANDING_FRAMES, times.size - 1)])

    def rise(plate: ForceSeries) -> float:
        sample = plate.resample([before, after]).vertical_N
        return float(np.nan_to_num(sample[1] - sample[0], nan=-np.inf))

    return max(plates, key=rise)


def rear_foot_load(recording: Recording, model: ModelDescription, contact_frame: int,
                   front_foot: str) -> dict[str, Any]:
    """The vertical load (N, BW) of each plate but the front foot's at front-foot contact.

    The front foot's plate is the one it lands on (:func:`landing_plate`); every other
    plate's load then is the rear foot's. JSON-ready; ``plates`` empty with one plate or
    none.
    """
    from anglesim.model.handedness import swap_sides

    plates = recording.plates
    if len(plates) < 2:
        return {"plates": [], "note": f"{len(plates)} plate(s): no rear-foot plate"}
    t = float(recording.points.time_s[contact_frame])
    weight = model.athlete_mass_kg * model.gravity_m_per_s2
    front = landing_plate(recording, contact_frame).plate
    rear = [{"plate": p.plate, "vertical_N": float(p.resample([t]).vertical_N[0]),
             "bw": float(p.resample([t]).vertical_N[0]) / weight} for p in plates if p.plate != front]
    other = swap_sides(front_foot) if front_foot in ("left", "right") else "other"
    return {"plates": rear, "front_foot_plate": front, "time_s": t,
            "note": f"the {other} (rear) foot's load at front-foot contact; part of the recorded total F1 compares, "
                    "which the model's front foot alone cannot give"}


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
