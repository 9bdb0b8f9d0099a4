"""Points of the model measured on the recording: the implement's seat and the contact points.

Some points of a model are not joint centres but where the recording says they are
(SPEC §1), each measured in the frame of its segment (origin at the proximal landmark,
x-axis towards the distal one, both projected on the plane: the description's
``[landmarks]``), as the median over frames:

- the **implement's seat** (the bowler's ``ball_seat`` on the hand): the implement's
  landmark (the ball marker), over the frames from front-foot contact to the frame before
  the lab's release, while it is held;
- each **contact point**: the recording's landmark named after the point, with the
  segment's side (the front foot's ``heel``, ``mtp_landmark`` and ``toe_landmark`` are
  ``left_heel_landmark``, ``left_mtp_landmark``, ``left_toe_landmark``; the default
  mapping reads them from ``LHEE`` (back of the heel), ``LMT1`` (dorsum over the first
  metatarsal head) and ``LHLX`` (top of the hallux)), over the phase.

With the contact points at landmarks, a vertical spring's natural length is the
landmark's height over the ground with the foot flat, as in the paper's Table 2 (toe
2.6, MTP 6.0, heel 5.1-6.1 cm). A point the recording has no landmark for keeps the
model's value (the toe and MTP joint centres; the heel rule of
:mod:`anglesim.recording.athlete`). The medians are robust to the few frames in which
the ball leaves the palm before the lab's release rule fires, and to marker noise.

:func:`model_with_landmarks` puts these measurements into a model description (a model
value: one per athlete, the median over the trials that measure it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial

__all__ = ["contact_landmark", "in_segment_frame", "measured_points", "model_with_landmarks", "with_point"]


def in_segment_frame(proximal: np.ndarray, distal: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``[along, across]`` (m) of planar ``point`` in the frame of a segment, per frame.

    Parameters
    ----------
    proximal, distal : (n, 2) arrays
        The segment's proximal and distal landmarks, m (the frame's origin and the
        direction of its x-axis).
    point : (n, 2) array, m

    Returns
    -------
    (n, 2) array
        ``across`` is along the x-axis turned 90° anticlockwise (docs/model.md).
    """
    axis = np.asarray(distal, float) - np.asarray(proximal, float)
    e = axis / np.linalg.norm(axis, axis=1)[:, None]
    n = np.stack([-e[:, 1], e[:, 0]], axis=1)
    d = np.asarray(point, float) - np.asarray(proximal, float)
    return np.stack([np.sum(d * e, axis=1), np.sum(d * n, axis=1)], axis=1)


def _median(values: np.ndarray) -> tuple[float, float] | None:
    finite = np.all(np.isfinite(values), axis=1)
    if not finite.any():
        return None
    m = np.median(values[finite], axis=0)
    return float(m[0]), float(m[1])


def contact_landmark(segment: str, point: str) -> str:
    """The recording landmark that places a contact point: the point's name with its
    segment's side and ``_landmark`` (``left_rearfoot``, ``heel`` -> ``left_heel_landmark``;
    ``mtp_landmark`` -> ``left_mtp_landmark``)."""
    side = segment.split("_", 1)[0]
    name = point if point.endswith("_landmark") else f"{point}_landmark"
    return f"{side}_{name}" if side in ("left", "right") else name


def measured_points(model: ModelDescription, segment_landmarks: Mapping[str, tuple[str, str]],
                    projected: Mapping[str, np.ndarray], held_frames: int,
                    implement_landmark: str | None = None) -> dict[str, tuple[float, float] | None]:
    """The model points a recording measures (module docstring), keyed ``<segment>.<point>``.

    Parameters
    ----------
    model : ModelDescription
    segment_landmarks : mapping segment -> (proximal, distal) landmark
    projected : mapping landmark -> (n, 2)
        Projected landmarks over the phase from front-foot contact.
    held_frames : int
        Frames from contact on in which the implement is held.
    implement_landmark : str, optional
        The implement's landmark (the ball marker), where the recording has one.

    Returns
    -------
    dict
        ``(along, across)`` in m, or None where the recording does not measure the point.
    """
    out: dict[str, tuple[float, float] | None] = {}

    def measure(segment: str, landmark: str | None, frames: slice) -> tuple[float, float] | None:
        proximal, distal = segment_landmarks[segment]
        if landmark is None or landmark not in projected or proximal not in projected or distal not in projected:
            return None
        return _median(in_segment_frame(projected[proximal][frames], projected[distal][frames],
                                        projected[landmark][frames]))

    imp = model.implement
    if imp is not None:
        out[f"{imp.segment}.{imp.point}"] = measure(imp.segment, implement_landmark, slice(0, held_frames)) \
            if held_frames > 0 else None
    for c in model.contact_points:
        out[f"{c.segment}.{c.point}"] = measure(c.segment, contact_landmark(c.segment, c.point), slice(None))
    return out


def with_point(model: ModelDescription, segment: str, point: str, local: tuple[float, float]) -> ModelDescription:
    """The model with the named point of a segment moved to ``local`` (segment frame, m)."""
    seg = model.segments[segment]
    if point not in seg.points:
        raise KeyError(f"model {model.name!r}: segment {segment!r} has no point {point!r}")
    points = dict(seg.points)
    points[point] = (float(local[0]), float(local[1]))
    return replace(model, segments={**model.segments, segment: replace(seg, points=points)})


def model_with_landmarks(model: ModelDescription, trials: Sequence[RecordedTrial]) -> ModelDescription:
    """The model with its implement seat and contact points from the recordings that measure them.

    Each point takes the median over the trials of their measurements (kept in each
    trial's ``metadata["landmarks_m"]`` by :func:`anglesim.recording.trial.prepare_trial`);
    a point no trial measures keeps the model's value. What was set, and from what, is
    written into the returned model's ``metadata["measured_points"]`` (one line each).
    """
    measured: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for t in trials:
        for key, value in (t.metadata.get("landmarks_m") or {}).items():
            if value is not None:
                segment, point = key.split(".", 1)
                measured.setdefault((segment, point), []).append(tuple(value))
    notes = []
    for (segment, point), values in measured.items():
        if segment not in model.segments or point not in model.segments[segment].points:
            continue
        local = tuple(float(v) for v in np.median(np.array(values), axis=0))
        model = with_point(model, segment, point, local)
        names = [t.name for t in trials if (t.metadata.get("landmarks_m") or {}).get(f"{segment}.{point}") is not None]
        notes.append(f"{segment}.{point} = [{local[0]:.4f}, {local[1]:.4f}] m: the median of {len(names)} "
                     f"recording(s) ({', '.join(names)})")
    if notes:
        model = replace(model, metadata={**model.metadata, "measured_points": notes})
    return model
