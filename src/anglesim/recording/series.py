"""The time-series vocabulary shared from reading a recording to the report.

Three immutable containers, in SI units and in the laboratory frame of the file
(axes are never swapped; the vertical axis is recorded instead):

* :class:`PointSeries` -- named 3D point trajectories (markers or joint
  centres), metres.
* :class:`ForceSeries` -- the ground reaction on the subject from one force
  plate (or the total over plates): force (N), moment about the lab origin
  (N m) and centre of pressure (m).
* :class:`Recording` -- a trial: points, plates, events, vertical axis and
  the subject's mass and height when the file gives them.

Times are seconds. For C3D files they are counted from the first frame of the
file (sample ``k`` of a series at rate ``r`` is at ``k / r``); table files keep
the times written in the file so that TRC and MOT of one trial stay aligned.
Gaps are NaN and are never filled without being asked (:meth:`PointSeries.fill_gaps`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .errors import RecordingError

__all__ = [
    "FilledGap",
    "ForceSeries",
    "PointSeries",
    "Recording",
    "find_gaps",
    "require_upward",
    "total_grf",
]

AXES = "xyz"

# Times of two series are compared to this fraction of a sample period: a
# window edge that falls within it of a sample takes that sample, so float
# noise in t0/t1 (0.1 + 0.2) does not drop the end samples.
_EDGE_FRACTION = 1e-6


def _frozen_array(values: np.ndarray, shape_tail: tuple[int, ...], what: str) -> np.ndarray:
    array = np.array(values, dtype=float, copy=True)
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail:
        raise ValueError(f"{what} must have shape (n, {', '.join(map(str, shape_tail))}); got {array.shape}")
    array.setflags(write=False)
    return array


def _frozen_time(values: np.ndarray) -> np.ndarray:
    time = np.array(values, dtype=float, copy=True)
    if time.ndim != 1:
        raise ValueError(f"time_s must be one-dimensional; got shape {time.shape}")
    if time.size > 1 and np.any(np.diff(time) <= 0):
        raise ValueError("time_s must be strictly increasing")
    time.setflags(write=False)
    return time


def _window_mask(time_s: np.ndarray, rate_hz: float, t0: float, t1: float) -> np.ndarray:
    if t1 < t0:
        raise ValueError(f"window end {t1} s is before its start {t0} s")
    slack = _EDGE_FRACTION / rate_hz
    return (time_s >= t0 - slack) & (time_s <= t1 + slack)


def _window(time_s: np.ndarray, rate_hz: float, t0: float, t1: float, source: Path | None,
            series: str) -> tuple[np.ndarray, int]:
    """The samples of ``t0 <= t <= t1`` (s) and the index of the first; a window that
    holds none is a RecordingError naming the file and the series."""
    mask = _window_mask(time_s, rate_hz, t0, t1)
    if not mask.any():
        raise RecordingError(
            source, series, None,
            f"has no sample in the window {t0:.4f}-{t1:.4f} s "
            f"(series spans {time_s[0]:.4f}-{time_s[-1]:.4f} s)",
        )
    return mask, int(np.flatnonzero(mask)[0])


def find_gaps(values: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive index ranges where a trajectory is missing.

    Parameters
    ----------
    values
        Array of shape ``(n, 3)`` (or ``(n,)``); a sample is missing when any
        of its components is NaN.

    Returns
    -------
    list of (int, int)
        ``(first, last)`` sample indices of each run of missing samples.
    """
    values = np.asarray(values, dtype=float)
    missing = np.isnan(values) if values.ndim == 1 else np.isnan(values).any(axis=1)
    if not missing.any():
        return []
    padded = np.concatenate(([False], missing, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


@dataclass(frozen=True)
class FilledGap:
    """A gap that :meth:`PointSeries.fill_gaps` filled, for the report.

    Attributes
    ----------
    name : str
        The series filled.
    first_frame, last_frame : int
        Inclusive frame range (counted from the first frame of the file).
    method : str
        ``"linear"``.
    """

    name: str
    first_frame: int
    last_frame: int
    method: str = "linear"


@dataclass(frozen=True)
class PointSeries:
    """Named 3D trajectories sampled at one rate.

    Parameters
    ----------
    time_s
        Sample times (s), shape ``(n,)``, strictly increasing.
    points
        Name -> array of shape ``(n, 3)``, metres, lab frame; NaN marks a gap.
    rate_hz
        Sampling rate (Hz).
    source
        File the series was read from.
    units_note
        How the file's units were converted (e.g. ``"POINT:UNITS mm -> m"``).
    first_index
        Frame index of sample 0 counted from the first frame of the file
        (non-zero after :meth:`window`); used to name frames in errors.
    vertical_axis
        Index (0, 1, 2 for x, y, z) of the lab vertical axis, when known.
    """

    time_s: np.ndarray
    points: Mapping[str, np.ndarray]
    rate_hz: float
    source: Path | None = None
    units_note: str = ""
    first_index: int = 0
    vertical_axis: int | None = None

    def __post_init__(self) -> None:
        time = _frozen_time(self.time_s)
        points = {}
        for name, values in self.points.items():
            array = _frozen_array(values, (3,), f"points[{name!r}]")
            if array.shape[0] != time.size:
                raise ValueError(f"points[{name!r}] has {array.shape[0]} samples but time_s has {time.size}")
            points[str(name)] = array
        if not self.rate_hz > 0:
            raise ValueError(f"rate_hz must be positive; got {self.rate_hz}")
        object.__setattr__(self, "time_s", time)
        object.__setattr__(self, "points", MappingProxyType(points))
        object.__setattr__(self, "rate_hz", float(self.rate_hz))
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    # -- access -------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """Names of the trajectories, in file order."""
        return list(self.points)

    @property
    def n_frames(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    def __getitem__(self, name: str) -> np.ndarray:
        """Trajectory ``name`` (m), shape ``(n, 3)``; RecordingError if absent."""
        try:
            return self.points[name]
        except KeyError:
            raise RecordingError(
                self.source, name, None, f"is absent (the series holds {len(self.points)} names)"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self.points

    def frame_of(self, time_s: float) -> int:
        """Frame index (from the first frame of the file) of the sample nearest ``time_s``."""
        return self.first_index + int(np.argmin(np.abs(self.time_s - time_s)))

    # -- transformations ------------------------------------------------------
    def select(self, names: Iterable[str]) -> PointSeries:
        """The series restricted to ``names`` (RecordingError if one is absent)."""
        return replace(self, points={name: self[name] for name in names})

    def window(self, t0: float, t1: float) -> PointSeries:
        """Samples with ``t0 <= t <= t1`` (s); frame numbering is kept."""
        mask, start = _window(self.time_s, self.rate_hz, t0, t1, self.source, "time")
        return replace(
            self,
            time_s=self.time_s[mask],
            points={name: values[mask] for name, values in self.points.items()},
            first_index=self.first_index + start,
        )

    # -- gaps -------------------------------------------------------------------
    def gaps(self, names: Iterable[str] | None = None) -> dict[str, list[tuple[int, int]]]:
        """Gaps of each trajectory as inclusive frame ranges from the first frame of the file.

        Only trajectories with at least one gap appear in the result.
        """
        selected = self.names if names is None else list(names)
        result = {}
        for name in selected:
            runs = find_gaps(self[name])
            if runs:
                result[name] = [(self.first_index + a, self.first_index + b) for a, b in runs]
        return result

    def require_complete(
        self, names: Iterable[str] | None = None, t0: float | None = None, t1: float | None = None
    ) -> None:
        """Raise a RecordingError for the first gap of ``names`` inside ``[t0, t1]`` (s).

        Parameters
        ----------
        names
            Trajectories to check (default: all).
        t0, t1
            The phase (s); default: the whole series.
        """
        start = self.time_s[0] if t0 is None else t0
        end = self.time_s[-1] if t1 is None else t1
        mask = _window_mask(self.time_s, self.rate_hz, start, end)
        inside = np.flatnonzero(mask)
        if inside.size == 0:
            raise RecordingError(self.source, "time", None, f"has no sample in the phase {start:.4f}-{end:.4f} s")
        lo, hi = int(inside[0]), int(inside[-1])
        for name in self.names if names is None else list(names):
            for a, b in find_gaps(self[name]):
                if b >= lo and a <= hi:
                    raise RecordingError(
                        self.source, name, (self.first_index + a, self.first_index + b), "has a gap",
                        time_s=(float(self.time_s[a]), float(self.time_s[b])),
                        context=f"inside the phase {self.first_index + lo}-{self.first_index + hi}, "
                        f"t = {self.time_s[lo]:.3f}-{self.time_s[hi]:.3f} s",
                    )

    def fill_gaps(
        self,
        max_frames: int,
        keep_out: tuple[float, float] | None = None,
        names: Iterable[str] | None = None,
    ) -> tuple[PointSeries, list[FilledGap]]:
        """Fill short interior gaps by linear interpolation, outside a protected phase.

        Opt-in only: nothing else in the package fills gaps. A gap is filled
        when it has valid samples on both sides, is at most ``max_frames``
        long and does not touch ``keep_out``; every other gap stays NaN.

        Parameters
        ----------
        max_frames
            Longest gap to fill (frames).
        keep_out
            ``(t0, t1)`` in s, typically the simulated phase; gaps touching it
            are left so that :meth:`require_complete` still reports them.
        names
            Trajectories to fill (default: all).

        Returns
        -------
        (PointSeries, list of FilledGap)
            The filled series and what was filled.
        """
        if keep_out is not None:
            protected = _window_mask(self.time_s, self.rate_hz, keep_out[0], keep_out[1])
        else:
            protected = np.zeros(self.n_frames, dtype=bool)
        selected = set(self.names if names is None else names)
        filled: list[FilledGap] = []
        points = {}
        for name, values in self.points.items():
            out = values
            if name in selected:
                for a, b in find_gaps(values):
                    interior = a > 0 and b < self.n_frames - 1
                    if not interior or b - a + 1 > max_frames or protected[a : b + 1].any():
                        continue
                    if out is values:
                        out = values.copy()
                    weight = (self.time_s[a : b + 1] - self.time_s[a - 1]) / (self.time_s[b + 1] - self.time_s[a - 1])
                    out[a : b + 1] = values[a - 1] + weight[:, None] * (values[b + 1] - values[a - 1])
                    filled.append(FilledGap(name, self.first_index + a, self.first_index + b))
            points[name] = out
        return replace(self, points=points), filled


@dataclass(frozen=True)
class ForceSeries:
    """The ground reaction on the subject from one force plate (or a total).

    Parameters
    ----------
    time_s
        Sample times (s), shape ``(n,)``.
    force_N
        Force of the ground on the subject (N), lab frame, shape ``(n, 3)``.
    moment_Nm
        Moment of that reaction about the lab origin (N m), lab frame,
        shape ``(n, 3)``. Taken about a common point so that plates add.
    cop_m
        Centre of pressure (m), lab frame, shape ``(n, 3)``; NaN where the
        plate is unloaded and the centre of pressure is undefined.
    rate_hz
        Sampling rate (Hz).
    plate
        Plate index in the file (0-based); ``-1`` for a total over plates.
    source
        File read.
    vertical_axis
        Index of the lab vertical axis (0, 1, 2); the vertical component of
        ``force_N`` is positive when the plate is loaded.
    first_index
        Sample index of sample 0 counted from the first sample of the file.
    """

    time_s: np.ndarray
    force_N: np.ndarray
    moment_Nm: np.ndarray
    cop_m: np.ndarray
    rate_hz: float
    plate: int = 0
    source: Path | None = None
    vertical_axis: int = 2
    first_index: int = 0

    def __post_init__(self) -> None:
        time = _frozen_time(self.time_s)
        for attribute in ("force_N", "moment_Nm", "cop_m"):
            array = _frozen_array(getattr(self, attribute), (3,), attribute)
            if array.shape[0] != time.size:
                raise ValueError(f"{attribute} has {array.shape[0]} samples but time_s has {time.size}")
            object.__setattr__(self, attribute, array)
        if not self.rate_hz > 0:
            raise ValueError(f"rate_hz must be positive; got {self.rate_hz}")
        if self.vertical_axis not in (0, 1, 2):
            raise ValueError(f"vertical_axis must be 0, 1 or 2; got {self.vertical_axis}")
        object.__setattr__(self, "time_s", time)
        object.__setattr__(self, "rate_hz", float(self.rate_hz))
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    @property
    def name(self) -> str:
        """``"plate k"`` or ``"total"``, as used in error messages."""
        return "total" if self.plate < 0 else f"plate {self.plate}"

    @property
    def vertical_N(self) -> np.ndarray:
        """Vertical component of the force (N), shape ``(n,)``."""
        return self.force_N[:, self.vertical_axis]

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    def window(self, t0: float, t1: float) -> ForceSeries:
        """Samples with ``t0 <= t <= t1`` (s)."""
        mask, start = _window(self.time_s, self.rate_hz, t0, t1, self.source, self.name)
        return replace(
            self,
            time_s=self.time_s[mask],
            force_N=self.force_N[mask],
            moment_Nm=self.moment_Nm[mask],
            cop_m=self.cop_m[mask],
            first_index=self.first_index + start,
        )

    def resample(self, times_s: Sequence[float] | np.ndarray) -> ForceSeries:
        """Linear interpolation of every component at ``times_s`` (s).

        Raises a RecordingError if a requested time is outside the series
        (no extrapolation). The returned series keeps ``rate_hz`` only as the
        nominal rate of the requested times when they are regular.
        """
        times = np.asarray(times_s, dtype=float)
        if times.ndim != 1 or times.size == 0:
            raise ValueError("times_s must be a non-empty one-dimensional array")
        slack = _EDGE_FRACTION / self.rate_hz
        outside = np.flatnonzero((times < self.time_s[0] - slack) | (times > self.time_s[-1] + slack))
        if outside.size:
            k = int(outside[0])
            raise RecordingError(
                self.source, self.name, None,
                f"cannot be resampled at t = {times[k]:.4f} s, outside the series "
                f"{self.time_s[0]:.4f}-{self.time_s[-1]:.4f} s",
            )
        clipped = np.clip(times, self.time_s[0], self.time_s[-1])

        def interp(values: np.ndarray) -> np.ndarray:
            return np.column_stack([np.interp(clipped, self.time_s, values[:, j]) for j in range(3)])

        rate = 1.0 / float(np.median(np.diff(times))) if times.size > 1 else self.rate_hz
        return replace(
            self,
            time_s=times,
            force_N=interp(self.force_N),
            moment_Nm=interp(self.moment_Nm),
            cop_m=interp(self.cop_m),
            rate_hz=rate,
            first_index=0,
        )


def require_upward(force: ForceSeries, loaded_N: float = 25.0) -> None:
    """Raise a RecordingError unless the vertical force is positive during loading.

    The package reads plates as the ground's force on the subject with the
    vertical axis pointing up; a negative vertical force under load means
    the file follows another convention (force on the plate, or an axis
    pointing down), which must not pass silently.

    Parameters
    ----------
    force
        The plate.
    loaded_N
        Samples with an absolute vertical force above this (N) count as loaded.
    """
    vertical = np.nan_to_num(force.vertical_N)
    loaded = np.abs(vertical) > loaded_N
    if loaded.any() and float(np.mean(vertical[loaded])) < 0:
        first = int(np.flatnonzero(loaded)[0])
        raise RecordingError(
            force.source, f"{force.name} vertical force", force.first_index + first,
            f"is negative along axis {AXES[force.vertical_axis]} during loading: either the vertical axis "
            "points down or the plate reports the force on the plate, not on the subject",
            time_s=float(force.time_s[first]),
        )


def total_grf(plates: Sequence[ForceSeries]) -> ForceSeries:
    """Total ground reaction over plates sampled on one time base.

    Forces and moments (about the lab origin) add. The total centre of
    pressure is the vertical-force-weighted mean of the plates' centres of
    pressure over loaded plates (exact for coplanar plates), NaN where no
    plate is loaded (positive vertical force).

    Parameters
    ----------
    plates
        At least one ForceSeries, all with the same times and vertical axis.

    Returns
    -------
    ForceSeries
        With ``plate = -1``.
    """
    if not plates:
        raise ValueError("total_grf needs at least one plate")
    first = plates[0]
    for other in plates[1:]:
        if other.vertical_axis != first.vertical_axis:
            raise RecordingError(other.source, other.name, None, "has a different vertical axis from plate 0")
        if other.time_s.shape != first.time_s.shape or not np.allclose(other.time_s, first.time_s):
            raise RecordingError(
                other.source, other.name, None,
                "is not sampled at the times of the first plate; resample before summing",
            )
    force = np.sum([p.force_N for p in plates], axis=0)
    moment = np.sum([p.moment_Nm for p in plates], axis=0)
    weights = np.stack([np.where(p.vertical_N > 0, p.vertical_N, 0.0) for p in plates])  # (k, n)
    cops = np.stack([np.nan_to_num(p.cop_m) for p in plates])  # (k, n, 3)
    weights = np.where(np.isnan(np.stack([p.cop_m[:, 0] for p in plates])), 0.0, weights)
    total_weight = weights.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.einsum("kn,knj->nj", weights, cops) / total_weight[:, None]
    cop[total_weight <= 0] = np.nan
    return ForceSeries(
        time_s=first.time_s,
        force_N=force,
        moment_Nm=moment,
        cop_m=cop,
        rate_hz=first.rate_hz,
        plate=-1,
        source=first.source,
        vertical_axis=first.vertical_axis,
        first_index=first.first_index,
    )


def _frozen_events(events: Mapping[str, Iterable[float]]) -> Mapping[str, tuple[float, ...]]:
    return MappingProxyType({str(k): tuple(sorted(float(t) for t in v)) for k, v in events.items()})


@dataclass(frozen=True)
class Recording:
    """One trial: points, force plates, events and subject data.

    Parameters
    ----------
    points
        Trajectories (m): the anglesim joint-centre names when a mapping was
        applied, otherwise the file's labels.
    plates
        One ForceSeries per force plate of the file, in file order.
    events
        Event name -> times (s from the first frame of the file), sorted.
        C3D events are named ``"<context> <label>"`` (``"Left Foot Strike"``),
        or just the label when the context is empty.
    vertical_axis
        Index (0, 1, 2) of the lab vertical axis.
    vertical_axis_source
        How it was found: ``"declared"``, ``"force plates"`` or ``"marker spread"``.
    mass_kg, height_m
        Subject mass (kg) and height (m) when the file gives them.
    source
        The file read.
    first_frame
        Number of the first frame stored in the file, 0-based as ezc3d
        counts (the C3D header's 1-based first frame minus one).
    raw_points
        The trajectories under the file's own labels, when a mapping was
        applied (``None`` otherwise).
    """

    points: PointSeries
    plates: Sequence[ForceSeries] = ()
    events: Mapping[str, Sequence[float]] = field(default_factory=dict)
    vertical_axis: int = 2
    vertical_axis_source: str = "declared"
    mass_kg: float | None = None
    height_m: float | None = None
    source: Path | None = None
    first_frame: int = 0
    raw_points: PointSeries | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "plates", tuple(self.plates))
        object.__setattr__(self, "events", _frozen_events(self.events))
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))
        if self.vertical_axis not in (0, 1, 2):
            raise ValueError(f"vertical_axis must be 0, 1 or 2; got {self.vertical_axis}")

    def total_grf(self) -> ForceSeries:
        """Total ground reaction over all plates (see :func:`total_grf`)."""
        if not self.plates:
            raise RecordingError(self.source, "FORCE_PLATFORM", None, "holds no force plate")
        return total_grf(self.plates)

    def window(self, t0: float, t1: float) -> Recording:
        """The trial restricted to ``t0 <= t <= t1`` (s); events outside are dropped."""
        events = {name: [t for t in times if t0 <= t <= t1] for name, times in self.events.items()}
        return replace(
            self,
            points=self.points.window(t0, t1),
            plates=[plate.window(t0, t1) for plate in self.plates],
            events={name: times for name, times in events.items() if times},
            raw_points=None if self.raw_points is None else self.raw_points.window(t0, t1),
        )

    def check_phase(self, t0: float, t1: float, names: Iterable[str] | None = None) -> None:
        """Raise a RecordingError if a trajectory of ``names`` has a gap in ``[t0, t1]`` (s)."""
        self.points.require_complete(names, t0, t1)
