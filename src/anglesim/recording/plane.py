"""The plane of the model and the model's angles from 3D joint centres.

A planar model lives in the vertical plane of the movement's direction (SPEC §3). This
module finds that plane from the recording (or takes it as declared), projects the joint
centres onto it, and turns the projections into what the model is driven with
(docs/model.md): segment orientations, relative joint angles ``angle:<joint>``, the
lengths and orientations of the two massless segments (``pelvis``, ``shoulder_girdle``)
and the head+trunk length ``length:trunk``.

Landmark names (the recording vocabulary)
-----------------------------------------
Which landmarks make which segment ends is declared by the model description's
``[landmarks]`` table (:class:`Layout`); the bundled bowler's are
``<side>_toe, <side>_mtp, <side>_ankle, <side>_knee, <side>_hip, <side>_shoulder,
<side>_elbow, <side>_wrist, <side>_hand`` for side in ``left``/``right``, and
``head_top``. ``hip_mid`` and ``shoulder_mid`` (midpoints of the left and right centres)
are added when absent. Only the bowling arm needs a wrist: the other forearm+hand runs
from elbow to hand.

Frames and signs
----------------
The model plane's X axis is horizontal in the direction of the movement, Y is vertical
up (the lab's vertical axis), and every angle is anticlockwise from +X, i.e. as seen from
the side ``forward x up`` (the athlete's right when facing the movement). All arrays are
SI: metres, radians.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from anglesim.model.description import ModelDescription, load_model
from anglesim.model.handedness import handed
from anglesim.recording.errors import RecordingError

__all__ = [
    "SIDES",
    "Layout",
    "bowler_layout",
    "MovementPlane",
    "movement_plane",
    "project",
    "add_mid_points",
    "segment_ends",
    "joint_definitions",
    "segment_orientations",
    "trunk_orientation",
    "scored_trunk_orientation",
    "trunk_length",
    "joint_angles",
    "massless_segments",
    "drive_channels",
]

SIDES = ("left", "right")

# Below this projected separation (m) the direction of a massless segment is undefined in
# practice (marker noise is ~mm); its orientation is interpolated there (massless_segments).
DEFAULT_MIN_SEPARATION_M = 0.01

# Below this horizontal displacement (m) of the path followed (the whole-body mass centre,
# or the mid-hip) the direction of movement is not found from the data; it must be declared.
DEFAULT_MIN_DISPLACEMENT_M = 0.05

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Layout:
    """Which landmarks make which part of a model: the model description's ``[landmarks]``.

    Attributes
    ----------
    root : str
        The root segment (its orientation is the free coordinate, e.g. the trunk).
    segments : dict of str to (str, str)
        Segment -> (proximal, distal) landmarks, in the description's order.
    joints : dict of str to (str, str)
        Joint -> (parent, child) segments, in the description's order.
    massless : dict of str to (str, str)
        Massless segment -> landmarks at ``ends[0]`` and ``ends[1]``.
    driven_lengths : tuple of str
        Segments whose length is a drive channel ``length:<name>``.
    implement : str or None
        The implement's landmark (``ball``) and ``implement_segment`` the segment holding it.
    contact_segments : tuple of str
        Segments carrying contact points (the front foot).
    massless_on : dict of str to str
        Massless segment -> the segment it sits on (its orientation is relative to that one's).
    trunk_line : (str, str) or None
        The landmarks of the scored trunk line where the model declares ``[model] trunk_line``
        (its points are named after the landmarks they stand for: the mid-hip and the head
        top); None: the root's own landmarks.
    """

    root: str
    segments: Mapping[str, tuple[str, str]]
    joints: Mapping[str, tuple[str, str]]
    massless: Mapping[str, tuple[str, str]]
    driven_lengths: tuple[str, ...] = ()
    implement: str | None = None
    implement_segment: str | None = None
    contact_segments: tuple[str, ...] = ()
    massless_on: Mapping[str, str] = field(default_factory=dict)
    trunk_line: tuple[str, str] | None = None

    @classmethod
    def from_model(cls, model: ModelDescription) -> Layout:
        """The layout a description declares; RecordingError if it has no ``[landmarks]``."""
        if model.landmarks is None:
            raise RecordingError(model.source, "[landmarks]", None,
                                 "is absent from the model description: declare which landmarks make which "
                                 "segment ends (docs/model.md)")
        lm = model.landmarks
        return cls(
            root=model.root,
            segments={name: lm.segments[name] for name in model.segments},
            joints={j.name: (j.parent, j.child) for j in model.joints},
            massless={m.name: lm.massless_segments[m.name] for m in model.massless_segments},
            driven_lengths=tuple(s.name for s in model.segments.values() if s.driven_length),
            implement=lm.implement,
            implement_segment=model.implement.segment if model.implement is not None else None,
            contact_segments=tuple(dict.fromkeys(c.segment for c in model.contact_points)),
            massless_on={m.name: m.on for m in model.massless_segments},
            trunk_line=_trunk_line_landmarks(model),
        )

    @property
    def release_landmark(self) -> str | None:
        """The landmark the ball leaves (the proximal end of the implement's segment: the wrist)."""
        return None if self.implement_segment is None else self.segments[self.implement_segment][0]

    @property
    def front_foot_landmarks(self) -> tuple[str, ...]:
        """The landmarks of the segments carrying contact points (ankle, MTP, toe)."""
        names = [n for s in self.contact_segments for n in self.segments[s]]
        return tuple(dict.fromkeys(names))

    def landmark_names(self) -> list[str]:
        """Every landmark the layout needs, ``<base>_mid`` given as its left and right."""
        names: list[str] = []
        for pair in list(self.segments.values()) + list(self.massless.values()):
            for name in pair:
                names += [f"left_{name[:-4]}", f"right_{name[:-4]}"] if name.endswith("_mid") else [name]
        return list(dict.fromkeys(names))


def _trunk_line_landmarks(model: ModelDescription) -> tuple[str, str] | None:
    line = model.metadata.get("trunk_line")
    if line is None:
        return None
    first, second = (str(end).split(".", 1)[1] for end in line)
    return first, second


@lru_cache(maxsize=8)
def bowler_layout(bowling_arm: str = "right", front_foot: str | None = None) -> Layout:
    """The layout of the bundled fast bowler, mirrored for a left-arm bowler (model.handedness)."""
    if bowling_arm not in SIDES:
        raise ValueError(f"bowling_arm must be 'left' or 'right', got {bowling_arm!r}")
    return Layout.from_model(handed(load_model(), bowling_arm, front_foot))


def _layout(layout: Layout | str) -> Layout:
    return bowler_layout(layout) if isinstance(layout, str) else layout


def segment_ends(layout: Layout | str = "right") -> dict[str, tuple[str, str]]:
    """Proximal and distal landmarks of every rigid segment, as the model declares them.

    The segment's orientation is the angle of the proximal -> distal vector (docs/model.md).
    For the bundled bowler: trunk mid-hip -> head top, thigh hip -> knee, shank knee -> ankle,
    rearfoot ankle -> MTP, forefoot MTP -> toe, upper arm shoulder -> elbow, bowling forearm
    elbow -> wrist, bowling hand wrist -> hand, non-bowling forearm+hand elbow -> hand.

    Parameters
    ----------
    layout : Layout or {"right", "left"}
        A model's layout, or the bowling arm of the bundled bowler.

    Returns
    -------
    dict of str to (str, str)
        Segment name -> (proximal, distal) landmark names, in the model file's order.
    """
    return dict(_layout(layout).segments)


def joint_definitions(layout: Layout | str = "right") -> dict[str, tuple[str, str]]:
    """The driven joints: joint name -> (parent segment, child segment), in the model's order.

    The angle channel of a joint is ``angle:<joint>`` = child orientation - parent orientation.
    """
    return dict(_layout(layout).joints)


# ---------------------------------------------------------------- the plane


@dataclass(frozen=True)
class MovementPlane:
    """The vertical plane of the movement, in the lab frame.

    Attributes
    ----------
    origin : ndarray, shape (3,)
        Lab position (m) of the plane's origin: the mid-hip's horizontal position at the
        first frame, at the lab's zero height (so that Y is height above the lab floor).
    forward : ndarray, shape (3,)
        Unit horizontal vector of the direction of movement (the plane's +X).
    up : ndarray, shape (3,)
        Unit vertical vector, up (the plane's +Y).
    declared : bool
        True if ``forward`` was declared rather than found from the mid-hip displacement.
    """

    origin: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    declared: bool = False
    path: str = "mid-hip"

    @property
    def lateral(self) -> np.ndarray:
        """Unit normal ``forward x up`` (the side from which angles look anticlockwise)."""
        return np.cross(self.forward, self.up)

    @property
    def ground_height_m(self) -> float:
        """Height (m) of the plane's origin, hence of the model's ground, on the lab's vertical axis."""
        return float(np.dot(self.origin, self.up))

    def at_ground(self, height_m: float) -> MovementPlane:
        """The same plane with its origin at ``height_m`` on the lab's vertical axis (Y = 0 there)."""
        horizontal = self.origin - np.dot(self.origin, self.up) * self.up
        return replace(self, origin=horizontal + float(height_m) * self.up)

    def angles_to_lab_axes_deg(self) -> dict[str, float]:
        """Angle (degrees, 0-180) between the direction of movement and each lab axis."""
        return {axis: float(np.degrees(np.arccos(np.clip(self.forward[i], -1.0, 1.0))))
                for axis, i in _AXES.items()}

    def report(self) -> dict[str, object]:
        """The plane for reports: origin, axes, what it was found from, its angles to the lab axes."""
        return {"origin_m": self.origin.tolist(), "forward": self.forward.tolist(), "up": self.up.tolist(),
                "from": "declared direction" if self.declared else f"horizontal displacement of the {self.path}",
                "ground_height_m": self.ground_height_m,
                "forward_angle_to_lab_axes_deg": self.angles_to_lab_axes_deg()}


def _vertical_unit(vertical_axis: str | int | ArrayLike) -> np.ndarray:
    if isinstance(vertical_axis, str):
        text = vertical_axis.strip().lower()
        sign = -1.0 if text.startswith("-") else 1.0
        text = text.lstrip("+-")
        if text not in _AXES:
            raise ValueError(f"vertical_axis must be x, y or z (optionally signed), got {vertical_axis!r}")
        up = np.zeros(3)
        up[_AXES[text]] = sign
        return up
    if isinstance(vertical_axis, (int, np.integer)):
        if not 0 <= int(vertical_axis) <= 2:
            raise ValueError(f"vertical_axis index must be 0, 1 or 2, got {vertical_axis}")
        up = np.zeros(3)
        up[int(vertical_axis)] = 1.0
        return up
    up = np.asarray(vertical_axis, dtype=float).reshape(3)
    norm = float(np.linalg.norm(up))
    if norm == 0.0 or not np.isfinite(norm):
        raise ValueError("vertical_axis vector must be finite and non-zero")
    return up / norm


def _points_array(points: Mapping[str, ArrayLike], name: str, dims: int) -> np.ndarray:
    if name not in points:
        raise RecordingError(None, name, None, "is absent", context=f"joint centres given: {sorted(points)}")
    array = np.asarray(points[name], dtype=float)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != dims:
        raise ValueError(f"joint centre {name!r} must be an (n, {dims}) array, got shape {array.shape}")
    bad = ~np.all(np.isfinite(array), axis=1)
    if np.any(bad):
        frames = np.flatnonzero(bad)
        raise RecordingError(None, name, (int(frames[0]), int(frames[-1])), "holds NaN (a gap)",
                             context=f"{frames.size} frame(s); fill gaps before projecting")
    return array


def _mid(points: Mapping[str, ArrayLike], name: str, dims: int) -> np.ndarray:
    """Landmark ``name``; a ``<base>_mid`` absent is the midpoint of ``left_<base>`` and ``right_<base>``."""
    if name in points or not name.endswith("_mid"):
        return _points_array(points, name, dims)
    base = name.removesuffix("_mid")
    return 0.5 * (_points_array(points, f"left_{base}", dims) + _points_array(points, f"right_{base}", dims))


def movement_plane(
    points: Mapping[str, ArrayLike],
    vertical_axis: str | int | ArrayLike = "z",
    direction: ArrayLike | None = None,
    *,
    path: ArrayLike | None = None,
    path_name: str = "whole-body mass centre",
    min_displacement_m: float = DEFAULT_MIN_DISPLACEMENT_M,
) -> MovementPlane:
    """The vertical plane containing the direction of movement.

    The direction is the horizontal displacement of ``path`` (the whole-body mass centre,
    :func:`anglesim.recording.inertia.mass_centre_3d`) from the first to the last frame
    given; without a path, that of the mid-hip (``hip_mid``, or the mean of ``left_hip``
    and ``right_hip``); or ``direction`` when declared. The mass centre is the right
    path: the mid-hip swings sideways as the pelvis turns (on baseball pitches by
    30-40 deg from the throwing direction), the mass centre does not. Pass the frames of
    the phase to be modelled. The origin is the mid-hip's horizontal position at the
    first frame, at the lab's zero height (:meth:`MovementPlane.at_ground` moves it).

    Parameters
    ----------
    points : mapping of str to array_like, shape (n, 3)
        Joint centres, lab frame, m.
    vertical_axis : {"x", "y", "z", "-x", ...} or int or array_like, optional
        The lab's vertical axis, pointing up (default ``"z"``; OpenSim-style labs use
        ``"y"``). A vector is normalised.
    direction : array_like, shape (3,), optional
        Declared direction of movement (lab frame); its horizontal part is used.
    min_displacement_m : float, optional
        Smallest horizontal displacement of the path (m) from which a direction is taken.
    path : array_like, shape (n, 3), optional
        The point whose displacement gives the direction (lab frame, m).
    path_name : str
        What ``path`` is, for reports and messages.

    Returns
    -------
    MovementPlane

    Raises
    ------
    ValueError
        If the direction is vertical, or the mid-hip moves less than
        ``min_displacement_m`` horizontally and no direction is declared.
    """
    up = _vertical_unit(vertical_axis)
    mid_hip = _mid(points, "hip_mid", 3)
    followed = mid_hip if path is None else np.atleast_2d(np.asarray(path, dtype=float))
    name = "mid-hip" if path is None else path_name
    if direction is None:
        displacement = followed[-1] - followed[0]
        declared = False
    else:
        displacement = np.asarray(direction, dtype=float).reshape(3)
        declared = True
    horizontal = displacement - np.dot(displacement, up) * up
    size = float(np.linalg.norm(horizontal))
    if declared and size < 1e-12:
        raise ValueError("the declared direction of movement is vertical")
    if not declared and size < min_displacement_m:
        raise ValueError(
            f"the {name} moves only {size:.3f} m horizontally over the frames given "
            f"(< {min_displacement_m} m): declare the direction of movement"
        )
    forward = horizontal / size
    first = mid_hip[0]
    origin = first - np.dot(first, up) * up
    return MovementPlane(origin=origin, forward=forward, up=up, declared=declared, path=name)


def project(points: Mapping[str, ArrayLike], plane: MovementPlane) -> dict[str, np.ndarray]:
    """Orthogonal projection of 3D points onto the model plane.

    Parameters
    ----------
    points : mapping of str to array_like, shape (n, 3)
        Lab frame, m.
    plane : MovementPlane

    Returns
    -------
    dict of str to ndarray, shape (n, 2)
        ``[:, 0]`` = X (m, forward along the movement from the plane's origin),
        ``[:, 1]`` = Y (m, up, height above the plane's origin: the ground).
    """
    basis = np.stack([plane.forward, plane.up], axis=1)  # (3, 2)
    return {name: (_points_array(points, name, 3) - plane.origin) @ basis for name in points}


def add_mid_points(points: Mapping[str, ArrayLike]) -> dict[str, np.ndarray]:
    """A copy of ``points`` with ``hip_mid`` and ``shoulder_mid`` added where absent.

    Works for 3D (n, 3) and projected (n, 2) points alike; a midpoint is added only if
    both its left and right centres are present.
    """
    out = {name: np.asarray(value, dtype=float) for name, value in points.items()}
    for base in ("hip", "shoulder"):
        left, right = out.get(f"left_{base}"), out.get(f"right_{base}")
        if f"{base}_mid" not in out and left is not None and right is not None:
            out[f"{base}_mid"] = 0.5 * (left + right)
    return out


# ---------------------------------------------------------------- angles


def _continuous(angle: np.ndarray) -> np.ndarray:
    """Unwrapped, and shifted by whole turns so that the first value lies in (-pi, pi]."""
    unwrapped = np.unwrap(angle)
    first = unwrapped[0]
    turns = np.ceil((first - np.pi) / (2.0 * np.pi))  # first - 2 pi turns in (-pi, pi]
    return unwrapped - 2.0 * np.pi * turns


def _direction_angle(vector: np.ndarray) -> np.ndarray:
    return np.arctan2(vector[:, 1], vector[:, 0])


def segment_orientations(projected: Mapping[str, ArrayLike], layout: Layout | str = "right") -> dict[str, np.ndarray]:
    """Absolute orientation of every rigid segment (angle of proximal -> distal vector).

    Parameters
    ----------
    projected : mapping of str to array_like, shape (n, 2)
        Projected landmarks (m).
    layout : Layout or {"right", "left"}
        The model's layout (:class:`Layout`), or the bowling arm of the bundled bowler.

    Returns
    -------
    dict of str to ndarray, shape (n,)
        Segment name -> orientation (rad, anticlockwise from +X), unwrapped over the frames
        and starting in (-pi, pi].

    Raises
    ------
    RecordingError
        If a landmark is absent or holds NaN.
    """
    points = add_mid_points(projected)
    out: dict[str, np.ndarray] = {}
    for segment, (proximal, distal) in segment_ends(layout).items():
        vector = _mid(points, distal, 2) - _mid(points, proximal, 2)
        out[segment] = _continuous(_direction_angle(vector))
    return out


def _root_vector(projected: Mapping[str, ArrayLike], layout: Layout | str) -> np.ndarray:
    points = add_mid_points(projected)
    proximal, distal = _layout(layout).segments[_layout(layout).root]
    return _mid(points, distal, 2) - _mid(points, proximal, 2)


def trunk_orientation(projected: Mapping[str, ArrayLike], layout: Layout | str = "right") -> np.ndarray:
    """Absolute orientation (rad) of the root segment (the trunk: mid-hip -> head top), unwrapped."""
    return _continuous(_direction_angle(_root_vector(projected, layout)))


def scored_trunk_orientation(projected: Mapping[str, ArrayLike], layout: Layout | str = "right") -> np.ndarray:
    """Absolute orientation (rad) of the scored trunk line (F3), unwrapped: the model's
    ``trunk_line`` landmarks (the two-segment trunk's mid-hip -> head top), else the root's."""
    layout = _layout(layout)
    if layout.trunk_line is None:
        return trunk_orientation(projected, layout)
    points = add_mid_points(projected)
    first, second = layout.trunk_line
    return _continuous(_direction_angle(_mid(points, second, 2) - _mid(points, first, 2)))


def trunk_length(projected: Mapping[str, ArrayLike], layout: Layout | str = "right") -> np.ndarray:
    """Projected length (m) of the root segment (the head+trunk: channel ``length:trunk``)."""
    return np.linalg.norm(_root_vector(projected, layout), axis=1)


def joint_angles(orientations: Mapping[str, ArrayLike], layout: Layout | str = "right") -> dict[str, np.ndarray]:
    """Relative joint angles, child minus parent orientation (docs/model.md).

    Parameters
    ----------
    orientations : mapping of str to array_like, shape (n,)
        Absolute segment orientations (rad), as from :func:`segment_orientations`.
    layout : Layout or {"right", "left"}

    Returns
    -------
    dict of str to ndarray, shape (n,)
        ``angle:<joint>`` -> relative angle (rad), unwrapped and starting in (-pi, pi], for
        the model's joints in its order.
    """
    out: dict[str, np.ndarray] = {}
    for joint, (parent, child) in joint_definitions(layout).items():
        for segment in (parent, child):
            if segment not in orientations:
                raise KeyError(f"joint {joint!r} needs the orientation of segment {segment!r}")
        relative = np.asarray(orientations[child], dtype=float) - np.asarray(orientations[parent], dtype=float)
        out[f"angle:{joint}"] = _continuous(relative)
    return out


def _line_orientation(separation: np.ndarray, min_separation_m: float) -> np.ndarray:
    """Direction of the separation line modulo pi, continuous, on every frame.

    Doubling the angle identifies a direction with its opposite, so unwrapping the doubled
    angle and halving it gives the line's direction kept continuous modulo pi; the first
    reliable frame keeps the separation's own direction (positive length there). Frames
    whose separation is shorter than ``min_separation_m`` have no reliable direction and
    are given one by linear interpolation (constant beyond the ends) between reliable
    frames; frames never reliable get NaN.
    """
    size = np.linalg.norm(separation, axis=1)
    reliable = size >= min_separation_m
    result = np.full(size.shape, np.nan)
    if not np.any(reliable):
        return result
    doubled = np.unwrap(2.0 * _direction_angle(separation[reliable]))
    frames = np.arange(size.size)
    result = np.interp(frames, frames[reliable], 0.5 * doubled)
    return result


def massless_segments(
    projected: Mapping[str, ArrayLike],
    layout: Layout | str = "right",
    *,
    min_separation_m: float = DEFAULT_MIN_SEPARATION_M,
) -> dict[str, np.ndarray]:
    """Length and orientation channels of the massless segments and the driven lengths.

    For a massless segment whose ends (``ends[0]``, ``ends[1]``) are at the landmarks
    (first, second) -- for the bowler (right, left) hip and shoulder centres -- the
    projected separation is ``s = second - first``. It passes through (or near) zero when
    the pelvis or shoulders turn through front-on, so the drive uses a **signed length**
    and a **continuous orientation**:

    * the absolute orientation ``phi`` is the direction of the line of ``s`` modulo pi,
      kept continuous over the frames (unwrapped), with ``phi`` equal to the direction of
      ``s`` itself at the first frame where ``|s| >= min_separation_m`` (so the length
      starts positive);
    * the length is the projection ``L = s . e`` with ``e = (cos phi, sin phi)``; it is
      negative where the centres have crossed over in the projection;
    * the channel ``orientation:<name>`` is ``phi`` less the orientation of the segment it
      sits on (docs/model.md; the root for the one-piece trunk, the pelvis for the
      two-segment trunk's hips), unwrapped and starting in (-pi, pi].

    Then ``mid -/+ (L/2) e`` reproduces the two projected centres exactly wherever
    ``|s| >= min_separation_m``. Where the separation is shorter, its direction is noise;
    ``phi`` is interpolated linearly across such frames (constant beyond the first and
    last reliable frame), so that a crossing through zero gives a sign change of ``L``
    rather than a spurious half-turn of ``phi``; there the centres are reproduced to
    within ``|s|/2 < min_separation_m / 2``. A separation that misses zero by more than
    ``min_separation_m`` (shoulders tilted as they turn) is followed as it is: ``phi``
    turns through the vertical and ``L`` stays positive. A segment whose separation is
    never reliable is given the orientation -pi/2 relative to the trunk and its length.

    Parameters
    ----------
    projected : mapping of str to array_like, shape (n, 2)
        Projected landmarks (m).
    layout : Layout or {"right", "left"}
    min_separation_m : float, optional
        Smallest projected separation (m) whose direction is trusted.

    Returns
    -------
    dict of str to ndarray, shape (n,)
        ``length:<massless>`` (m) and ``orientation:<massless>`` (rad) of each massless
        segment, then ``length:<segment>`` (m, proximal to distal landmark) of each
        driven-length segment (the bowler's ``length:trunk``, mid-hip to head top).
    """
    layout = _layout(layout)
    points = add_mid_points(projected)
    trunk = trunk_orientation(points, layout)
    out: dict[str, np.ndarray] = {}
    for name, (first, second) in layout.massless.items():
        host = layout.massless_on.get(name, layout.root)
        if host == layout.root:
            base = trunk
        else:
            proximal, distal = layout.segments[host]
            base = _continuous(_direction_angle(_mid(points, distal, 2) - _mid(points, proximal, 2)))
        separation = _mid(points, second, 2) - _mid(points, first, 2)
        phi = _line_orientation(separation, min_separation_m)
        if np.all(np.isnan(phi)):
            phi = base - 0.5 * np.pi
        unit = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        out[f"length:{name}"] = np.einsum("ij,ij->i", separation, unit)
        # Shift by whole turns only: a half-turn would flip the sign of the length.
        out[f"orientation:{name}"] = _continuous(phi - base)
    for name in layout.driven_lengths:
        proximal, distal = layout.segments[name]
        out[f"length:{name}"] = np.linalg.norm(_mid(points, distal, 2) - _mid(points, proximal, 2), axis=1)
    return out


def drive_channels(
    projected: Mapping[str, ArrayLike],
    layout: Layout | str = "right",
    *,
    min_separation_m: float = DEFAULT_MIN_SEPARATION_M,
) -> dict[str, np.ndarray]:
    """Every drive channel of the model from projected landmarks.

    Returns
    -------
    dict of str to ndarray, shape (n,)
        The ``angle:<joint>`` channels of :func:`joint_angles` followed by those of
        :func:`massless_segments` (rad and m). The root's orientation, a free coordinate
        and not a drive, is :func:`trunk_orientation`.
    """
    channels = joint_angles(segment_orientations(projected, layout), layout)
    channels.update(massless_segments(projected, layout, min_separation_m=min_separation_m))
    return channels
