"""Points of the model measured on the recording: the ball's seat and the heel landmark.

Two points of the bowling model are not joint centres but where the recording says they
are (SPEC §1):

- the **ball seat** on the bowling hand: the ball marker in the hand's frame (origin at
  the wrist centre, x-axis towards the hand landmark, both projected on the plane),
  the median over the frames from front-foot contact to the frame before the lab's
  release, while the ball is held;
- the **heel landmark** of each foot (``<side>_heel``, mapped like any other point;
  optional in a mapping): in the rearfoot's frame (origin at the ankle centre, x-axis
  towards the MTP centre), the median over the phase.

The toe and MTP contact points are the toe and MTP landmarks already (the forefoot's and
rearfoot's distal ends). With all three contact points at landmarks, a vertical spring's
natural length is the landmark's height over the ground with the foot flat, as in the
paper's Table 2. The medians are robust to the few frames in which the ball leaves the
palm before the lab's release rule fires, and to marker noise.

:func:`model_with_landmarks` puts these measurements into a model description (a model
value: one seat and one heel per athlete, the median over the trials that carry them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial

__all__ = ["BALL_SEAT_POINT", "HEEL_POINT", "ball_seat", "heel_landmark", "in_segment_frame",
           "model_with_landmarks", "with_point"]

#: The implement's seat: a named point of the bowling hand.
BALL_SEAT_POINT = "ball_seat"
#: The heel contact point: a named point of each rearfoot.
HEEL_POINT = "heel"


def in_segment_frame(proximal: np.ndarray, distal: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``[along, across]`` (m) of planar ``point`` in the frame of a segment, per frame.

    Parameters
    ----------
    proximal, distal : (n, 2) arrays
        The segment's proximal and distal joint centres, m (the frame's origin and the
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


def ball_seat(projected: Mapping[str, np.ndarray], held_frames: int, bowling_arm: str = "right"
              ) -> tuple[float, float] | None:
    """The ball's seat in the bowling hand's frame, m (module docstring).

    Parameters
    ----------
    projected : mapping name -> (n, 2)
        Projected points of the phase from front-foot contact: ``<arm>_wrist``,
        ``<arm>_hand`` and ``ball``.
    held_frames : int
        Frames from contact on in which the ball is held (contact to the frame before
        the lab's release).

    Returns
    -------
    (along, across) or None
        None where the recording has no ball marker or no held frame.
    """
    if "ball" not in projected or held_frames < 1:
        return None
    k = slice(0, held_frames)
    local = in_segment_frame(projected[f"{bowling_arm}_wrist"][k], projected[f"{bowling_arm}_hand"][k],
                             projected["ball"][k])
    return _median(local)


def heel_landmark(projected: Mapping[str, np.ndarray], side: str) -> tuple[float, float] | None:
    """The ``<side>_heel`` landmark in that rearfoot's frame (ankle to MTP), m, or None
    where the recording has no such landmark."""
    name = f"{side}_heel"
    if name not in projected:
        return None
    return _median(in_segment_frame(projected[f"{side}_ankle"], projected[f"{side}_mtp"], projected[name]))


def with_point(model: ModelDescription, segment: str, point: str, local: tuple[float, float]) -> ModelDescription:
    """The model with the named point of a segment moved to ``local`` (segment frame, m)."""
    seg = model.segments[segment]
    if point not in seg.points:
        raise KeyError(f"model {model.name!r}: segment {segment!r} has no point {point!r}")
    points = dict(seg.points)
    points[point] = (float(local[0]), float(local[1]))
    return replace(model, segments={**model.segments, segment: replace(seg, points=points)})


def model_with_landmarks(model: ModelDescription, trials: Sequence[RecordedTrial]) -> ModelDescription:
    """The model with its ball seat and heel points from the recordings that measure them.

    Each point takes the median over the trials of their measurements (kept in each
    trial's ``metadata["landmarks_m"]`` by :func:`anglesim.recording.trial.prepare_trial`);
    a point no trial measures keeps the model's value. What was set, and from what, is
    written into the returned model's ``metadata["landmarks"]``.
    """
    measured: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for t in trials:
        for key, value in (t.metadata.get("landmarks_m") or {}).items():
            if value is not None:
                segment, point = key.split(".", 1)
                measured.setdefault((segment, point), []).append(tuple(value))
    notes = {}
    for (segment, point), values in measured.items():
        if segment not in model.segments or point not in model.segments[segment].points:
            continue
        local = tuple(float(v) for v in np.median(np.array(values), axis=0))
        model = with_point(model, segment, point, local)
        notes[f"{segment}.{point}"] = {"m": list(local), "from": [t.name for t in trials
                                                                  if (t.metadata.get("landmarks_m") or {}).get(
                                                                      f"{segment}.{point}") is not None]}
    if notes:
        model = replace(model, metadata={**model.metadata, "landmarks": notes})
    return model
