"""The model description: what a planar angle-driven model is, read from a TOML file.

A description is data, not code: segments with their inertia and named points, the
tree of joints, massless segments of driven length and orientation, segments of driven
length, wobbling masses, contact points and an implement. The conventions (frames, signs,
what each channel means) are stated once in ``docs/model.md``.

A description is validated when it is read; an inconsistent one is refused with a
:class:`ModelError` that says where (``"fast_bowler.toml: joint 'left_knee': parent
'left_thig' is not a segment"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from anglesim.files import read_toml

VARIANTS = ("PM", "HM", "TM")

# The readings of the spring-dampers of paper Eq. 5 (wobbling masses) and 6 (the held
# implement), docs/model.md: "radial" damps only the rate of the distance,
# ``R = -(s |v|^n + d d|v|/dt) v_hat``; "vector" damps the whole relative velocity,
# ``R = -s |v|^n v_hat - d vdot``. The engine's codes are the positions in this tuple.
LAW_READINGS = ("radial", "vector")
# Defaults, each decided by measurement (docs/model.md, "Laws"): "vector" holds the ball
# with Table 2's s7 and d8 and keeps the wobbling masses nearer their limits.
DEFAULT_IMPLEMENT_LAW = "vector"
DEFAULT_WOBBLING_LAW = "vector"


class ModelError(ValueError):
    """An inconsistent model description; the message names the file and the entry."""


@dataclass(frozen=True)
class Segment:
    """A rigid segment of the plane.

    Attributes
    ----------
    name : str
    mass_kg : float
    com_m : tuple[float, float]
        Mass centre in the segment frame ``[along, across]``, m (origin at the proximal
        joint centre, x-axis toward the distal one).
    inertia_kg_m2 : float
        Moment of inertia about the mass centre, perpendicular to the plane, kg m².
    length_m : float
        Proximal to distal joint centre, m (the nominal length of a driven-length segment).
    points : dict[str, tuple[float, float]]
        Named points in the segment frame, m.
    driven_length : bool
        Whether the length follows the channel ``length:<name>`` (docs/model.md).
    length_inertia : str
        How a driven-length segment's moment of inertia follows its length: one of
        ``LENGTH_INERTIA_RULES``.
    """

    name: str
    mass_kg: float
    com_m: tuple[float, float]
    inertia_kg_m2: float
    length_m: float
    points: dict[str, tuple[float, float]] = field(default_factory=dict)
    driven_length: bool = False
    length_inertia: str = "radius_of_gyration_proportional"


# How a driven-length segment's moment of inertia follows its length L (nominal L0):
# "radius_of_gyration_proportional": I = I0 (L/L0)^2 (docs/model.md); "constant": I = I0.
LENGTH_INERTIA_RULES = ("radius_of_gyration_proportional", "constant")


@dataclass(frozen=True)
class Joint:
    """A pin joint: ``angle:<name>`` is ``beta_child - beta_parent``, rad.

    ``at`` is a point of the parent (``"knee"``) or an end of a massless segment
    (``"pelvis.left"``). ``drive`` is ``"angle"`` (the angle follows its channel) or
    ``"torque"`` (the angle is free, moved by the joint's torque generators);
    ``range_rad`` is the anatomical range of the angle (lower, upper), beyond which a
    torque-driven joint meets a passive spring-damper (None: no limit).
    """

    name: str
    parent: str
    child: str
    at: str
    drive: str = "angle"
    range_rad: tuple[float, float] | None = None


#: How a joint's angle is set: from its drive channel, or by torques (docs/model.md).
JOINT_DRIVES = ("angle", "torque")


@dataclass(frozen=True)
class MasslessSegment:
    """A massless segment of driven (signed) length and orientation, mid-point on ``on``.

    ``ends[0]`` is at ``mid - (L/2) e`` and ``ends[1]`` at ``mid + (L/2) e`` with
    ``e`` at angle ``beta_on + alpha``.
    """

    name: str
    on: str
    at: str
    ends: tuple[str, str]
    driven_in: tuple[str, ...]


@dataclass(frozen=True)
class WobblingMass:
    """A wobbling mass: ``fraction`` of its segment's mass, free to translate (2 DOF).

    Attributes
    ----------
    attachment_m : tuple[float, float] or None
        Attachment on the fixed part, segment frame, m; None means the segment's mass
        centre.
    inertia_fraction : float or None
        Its share of the segment's moment of inertia; None means ``fraction``.
    group : str
        Masses of one group share their viscoelastic coefficients (paper Eq. 5).
    law : str
        The reading of Eq. 5, one of ``LAW_READINGS``.
    """

    name: str
    segment: str
    fraction: float
    group: str
    attachment_m: tuple[float, float] | None = None
    inertia_fraction: float | None = None
    law: str = DEFAULT_WOBBLING_LAW


@dataclass(frozen=True)
class ContactPoint:
    """A point of a segment that meets the ground through paper Eq. 1–2."""

    name: str
    segment: str
    point: str


@dataclass(frozen=True)
class Implement:
    """A point mass held by the spring-damper of paper Eq. 6 until its release time.

    ``point`` is its seat: a named point of ``segment`` (the bowler's ``ball_seat`` on
    the hand, set from the recording's ball marker where there is one). ``law`` is the
    reading of Eq. 6, one of ``LAW_READINGS``.
    """

    name: str
    mass_kg: float
    segment: str
    point: str
    stiffness_N_per_m: float
    damping_N_s_per_m: float
    law: str = DEFAULT_IMPLEMENT_LAW


@dataclass(frozen=True)
class Landmarks:
    """Which recorded landmarks make the model (docs/model.md, "From a recording").

    Declared in the description's ``[landmarks]`` table, so that the recording side reads
    any model from its TOML and a mapping, without code of its own per model.

    Attributes
    ----------
    segments : dict[str, tuple[str, str]]
        Segment -> (proximal, distal) landmark names: the segment's orientation is the
        angle of the projected proximal -> distal vector, a driven length its length. A
        name ``<base>_mid`` absent from a recording is the midpoint of ``left_<base>`` and
        ``right_<base>``.
    massless_segments : dict[str, tuple[str, str]]
        Massless segment -> landmarks at its ``ends[0]`` and ``ends[1]``.
    implement : str
        The landmark of the implement (the ball marker), if any.
    """

    segments: dict[str, tuple[str, str]]
    massless_segments: dict[str, tuple[str, str]] = field(default_factory=dict)
    implement: str | None = None


@dataclass(frozen=True)
class ModelDescription:
    """A validated planar model description. Build with :func:`load_model`."""

    name: str
    source: str
    gravity_m_per_s2: float
    root: str
    segments: dict[str, Segment]
    joints: tuple[Joint, ...]
    massless_segments: tuple[MasslessSegment, ...]
    wobbling_masses: tuple[WobblingMass, ...]
    contact_points: tuple[ContactPoint, ...]
    implement: Implement | None
    metadata: dict[str, Any] = field(default_factory=dict)
    landmarks: Landmarks | None = None

    @property
    def athlete_mass_kg(self) -> float:
        """Mass of all segments (wobbling masses included, implement excluded), kg."""
        return sum(s.mass_kg for s in self.segments.values())

    def joint_of(self, child: str) -> Joint:
        """The joint from which segment ``child`` hangs."""
        for joint in self.joints:
            if joint.child == child:
                return joint
        raise KeyError(child)

    def segment_order(self) -> tuple[str, ...]:
        """Segments ordered root first, every parent before its children."""
        order = [self.root]
        for joint in self.joints:  # validated: joints are stored parent-first
            order.append(joint.child)
        return tuple(order)

    def wobbling_groups(self) -> tuple[str, ...]:
        """The distinct wobbling-mass groups, in order of first appearance."""
        return tuple(dict.fromkeys(w.group for w in self.wobbling_masses))

    def drive_channels(self, variant: str) -> tuple[str, ...]:
        """The channels a drive must provide for ``variant`` (docs/model.md)."""
        check_variant(variant)
        channels = [f"angle:{j.name}" for j in self.joints]
        for m in self.massless_segments:
            if variant in m.driven_in:
                channels += [f"length:{m.name}", f"orientation:{m.name}"]
        for s in self.segments.values():
            if s.driven_length and variant == "TM":
                channels.append(f"length:{s.name}")
        return tuple(channels)

    def massless_driven(self, segment: MasslessSegment, variant: str) -> bool:
        """Whether a massless segment is driven (else of zero length) in ``variant``."""
        check_variant(variant)
        return variant in segment.driven_in

    def length_driven(self, segment: Segment, variant: str) -> bool:
        """Whether a segment's length follows its channel in ``variant`` (TM only)."""
        check_variant(variant)
        return segment.driven_length and variant == "TM"


def check_variant(variant: str) -> None:
    """Refuse a variant name other than PM, HM, TM."""
    if variant not in VARIANTS:
        raise ModelError(f"unknown variant {variant!r}: choose one of {', '.join(VARIANTS)}")


def bundled_model_path(name: str = "fast_bowler") -> Path:
    """Path of a model description shipped with the package (``data/models/<name>.toml``)."""
    path = resources.files("anglesim") / "data" / "models" / f"{name}.toml"
    return Path(str(path))


def load_model(path: str | Path | None = None) -> ModelDescription:
    """Read and validate a model description.

    Parameters
    ----------
    path : str or Path, optional
        A TOML description, or the name of a bundled one (``"fast_bowler"``).
        Default: the bundled 16-segment fast bowler.

    Raises
    ------
    ModelError
        The description is inconsistent; the message says where.
    """
    if path is None:
        path = bundled_model_path()
    elif not Path(path).suffix and not Path(path).exists():
        path = bundled_model_path(str(path))
    path = Path(path)
    raw = read_toml(path, ModelError, "model description")
    return model_from_dict(raw, source=str(path))


def model_from_dict(raw: Mapping[str, Any], source: str = "<dict>") -> ModelDescription:
    """Build and validate a description from its TOML structure (see :func:`load_model`)."""
    where = Path(source).name
    model = _table(raw, "model", where)
    segments = {}
    for i, entry in enumerate(_list(raw, "segment", where)):
        seg = _segment(entry, f"{where}: segment #{i + 1}")
        if seg.name in segments:
            raise ModelError(f"{where}: segment {seg.name!r} is declared twice")
        segments[seg.name] = seg
    root = _get(model, "root", str, f"{where}: [model]")
    if root not in segments:
        raise ModelError(f"{where}: [model] root {root!r} is not a segment")
    massless = tuple(
        _massless(e, f"{where}: massless_segment #{i + 1}") for i, e in enumerate(raw.get("massless_segment", []))
    )
    joints = tuple(_joint(e, f"{where}: joint #{i + 1}") for i, e in enumerate(_list(raw, "joint", where)))
    wobbling = tuple(
        _wobbling(e, f"{where}: wobbling_mass #{i + 1}") for i, e in enumerate(raw.get("wobbling_mass", []))
    )
    contacts = tuple(
        _contact(e, f"{where}: contact_point #{i + 1}") for i, e in enumerate(raw.get("contact_point", []))
    )
    implement = _implement(raw["implement"], f"{where}: [implement]") if "implement" in raw else None
    landmarks = _landmarks(raw["landmarks"], f"{where}: [landmarks]") if "landmarks" in raw else None
    description = ModelDescription(
        name=_get(model, "name", str, f"{where}: [model]"),
        source=source,
        gravity_m_per_s2=float(model.get("gravity_m_per_s2", 9.81)),
        root=root,
        segments=segments,
        joints=_parent_first(joints, root, where),
        massless_segments=massless,
        wobbling_masses=wobbling,
        contact_points=contacts,
        implement=implement,
        metadata={k: v for k, v in model.items() if k not in ("name", "root", "gravity_m_per_s2")},
        landmarks=landmarks,
    )
    _validate(description, where)
    return description


def description_to_dict(description: ModelDescription) -> dict[str, Any]:
    """The TOML structure of a description (the inverse of ``model_from_dict``)."""
    model: dict[str, Any] = {"name": description.name, "root": description.root,
                             "gravity_m_per_s2": description.gravity_m_per_s2}
    model.update(description.metadata)
    raw: dict[str, Any] = {"model": model, "segment": []}
    for s in description.segments.values():
        entry: dict[str, Any] = {"name": s.name, "mass_kg": s.mass_kg, "com_m": list(s.com_m),
                                 "inertia_kg_m2": s.inertia_kg_m2, "length_m": s.length_m}
        if s.driven_length:
            entry["driven_length"] = True
            entry["length_inertia"] = s.length_inertia
        entry["points"] = {k: list(v) for k, v in s.points.items()}
        raw["segment"].append(entry)
    if description.massless_segments:
        raw["massless_segment"] = [{"name": m.name, "on": m.on, "at": m.at, "ends": list(m.ends),
                                    "driven_in": list(m.driven_in)} for m in description.massless_segments]
    raw["joint"] = []
    for j in description.joints:
        entry = {"name": j.name, "parent": j.parent, "child": j.child, "at": j.at}
        if j.drive != "angle":
            entry["drive"] = j.drive
        if j.range_rad is not None:
            entry["range_deg"] = [math.degrees(v) for v in j.range_rad]
        raw["joint"].append(entry)
    if description.wobbling_masses:
        raw["wobbling_mass"] = []
        for w in description.wobbling_masses:
            entry = {"name": w.name, "segment": w.segment, "fraction": w.fraction, "group": w.group, "law": w.law}
            if w.attachment_m is not None:
                entry["attachment_m"] = list(w.attachment_m)
            if w.inertia_fraction is not None:
                entry["inertia_fraction"] = w.inertia_fraction
            raw["wobbling_mass"].append(entry)
    if description.contact_points:
        raw["contact_point"] = [{"name": c.name, "segment": c.segment, "point": c.point}
                                for c in description.contact_points]
    if description.implement is not None:
        i = description.implement
        raw["implement"] = {"name": i.name, "mass_kg": i.mass_kg, "segment": i.segment, "point": i.point,
                            "stiffness_N_per_m": i.stiffness_N_per_m, "damping_N_s_per_m": i.damping_N_s_per_m,
                            "law": i.law}
    if description.landmarks is not None:
        lm = description.landmarks
        raw["landmarks"] = {"segments": {k: list(v) for k, v in lm.segments.items()}}
        if lm.massless_segments:
            raw["landmarks"]["massless_segments"] = {k: list(v) for k, v in lm.massless_segments.items()}
        if lm.implement is not None:
            raw["landmarks"]["implement"] = lm.implement
    return raw



# --- parsing -------------------------------------------------------------------------


def _table(raw: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    if key not in raw or not isinstance(raw[key], Mapping):
        raise ModelError(f"{where}: a [{key}] table is required")
    return raw[key]


def _list(raw: Mapping[str, Any], key: str, where: str) -> list:
    value = raw.get(key)
    if not isinstance(value, list) or not value:
        raise ModelError(f"{where}: at least one [[{key}]] entry is required")
    return value


def _get(entry: Mapping[str, Any], key: str, kind: type, where: str, default: Any = ...) -> Any:
    if key not in entry:
        if default is ...:
            raise ModelError(f"{where}: '{key}' is required")
        return default
    value = entry[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind):
        raise ModelError(f"{where}: '{key}' must be a {kind.__name__}, not {value!r}")
    return value


def _pair(value: Any, where: str, key: str) -> tuple[float, float]:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise ModelError(f"{where}: '{key}' must be a pair [along, across] in m, not {value!r}")
    return float(value[0]), float(value[1])


def _segment(entry: Mapping[str, Any], where: str) -> Segment:
    name = _get(entry, "name", str, where)
    where = f"{where.rsplit(':', 1)[0]}: segment {name!r}"
    points = {str(k): _pair(v, where, f"points.{k}") for k, v in entry.get("points", {}).items()}
    return Segment(
        name=name,
        mass_kg=_get(entry, "mass_kg", float, where),
        com_m=_pair(entry.get("com_m"), where, "com_m"),
        inertia_kg_m2=_get(entry, "inertia_kg_m2", float, where),
        length_m=_get(entry, "length_m", float, where),
        points=points,
        driven_length=_get(entry, "driven_length", bool, where, False),
        length_inertia=_get(entry, "length_inertia", str, where, "radius_of_gyration_proportional"),
    )


def _joint(entry: Mapping[str, Any], where: str) -> Joint:
    name = _get(entry, "name", str, where)
    where = f"{where.rsplit(':', 1)[0]}: joint {name!r}"
    drive = _get(entry, "drive", str, where, "angle")
    if drive not in JOINT_DRIVES:
        raise ModelError(f"{where}: 'drive' must be one of {', '.join(JOINT_DRIVES)}, not {drive!r}")
    limits = None
    if "range_deg" in entry:
        value = entry["range_deg"]
        if (not isinstance(value, list) or len(value) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            raise ModelError(f"{where}: 'range_deg' must be [lower, upper] in degrees, not {value!r}")
        lo, hi = float(value[0]), float(value[1])
        if not lo < hi:
            raise ModelError(f"{where}: 'range_deg' must be [lower, upper] with lower < upper, not {entry['range_deg']!r}")
        limits = (math.radians(lo), math.radians(hi))
    return Joint(name, _get(entry, "parent", str, where), _get(entry, "child", str, where), _get(entry, "at", str, where),
                 drive, limits)


def _massless(entry: Mapping[str, Any], where: str) -> MasslessSegment:
    name = _get(entry, "name", str, where)
    where = f"{where.rsplit(':', 1)[0]}: massless_segment {name!r}"
    ends = entry.get("ends")
    if not isinstance(ends, list) or len(ends) != 2 or not all(isinstance(e, str) for e in ends) or ends[0] == ends[1]:
        raise ModelError(f"{where}: 'ends' must name two different ends, not {ends!r}")
    driven_in = entry.get("driven_in", [])
    for v in driven_in:
        if v not in VARIANTS:
            raise ModelError(f"{where}: 'driven_in' names an unknown variant {v!r}")
    return MasslessSegment(name, _get(entry, "on", str, where), _get(entry, "at", str, where), (ends[0], ends[1]), tuple(driven_in))


def _wobbling(entry: Mapping[str, Any], where: str) -> WobblingMass:
    name = _get(entry, "name", str, where)
    where = f"{where.rsplit(':', 1)[0]}: wobbling_mass {name!r}"
    attachment = entry.get("attachment_m")
    inertia_fraction = entry.get("inertia_fraction")
    return WobblingMass(
        name=name,
        segment=_get(entry, "segment", str, where),
        fraction=_get(entry, "fraction", float, where),
        group=_get(entry, "group", str, where),
        attachment_m=None if attachment is None else _pair(attachment, where, "attachment_m"),
        inertia_fraction=None if inertia_fraction is None else _get(entry, "inertia_fraction", float, where),
        law=_law(entry, where, DEFAULT_WOBBLING_LAW),
    )


def _law(entry: Mapping[str, Any], where: str, default: str) -> str:
    law = _get(entry, "law", str, where, default)
    if law not in LAW_READINGS:
        raise ModelError(f"{where}: 'law' must be one of {', '.join(LAW_READINGS)}, not {law!r}")
    return law


def _contact(entry: Mapping[str, Any], where: str) -> ContactPoint:
    name = _get(entry, "name", str, where)
    where = f"{where.rsplit(':', 1)[0]}: contact_point {name!r}"
    return ContactPoint(name, _get(entry, "segment", str, where), _get(entry, "point", str, where))


def _implement(entry: Mapping[str, Any], where: str) -> Implement:
    return Implement(
        name=_get(entry, "name", str, where),
        mass_kg=_get(entry, "mass_kg", float, where),
        segment=_get(entry, "segment", str, where),
        point=_get(entry, "point", str, where),
        stiffness_N_per_m=_get(entry, "stiffness_N_per_m", float, where),
        damping_N_s_per_m=_get(entry, "damping_N_s_per_m", float, where),
        law=_law(entry, where, DEFAULT_IMPLEMENT_LAW),
    )


def _landmark_pairs(table: Any, where: str, key: str) -> dict[str, tuple[str, str]]:
    if not isinstance(table, Mapping):
        raise ModelError(f"{where}: '{key}' must be a table of name = [proximal, distal]")
    out = {}
    for name, pair in table.items():
        if not isinstance(pair, list) or len(pair) != 2 or not all(isinstance(v, str) and v for v in pair):
            raise ModelError(f"{where}: '{key}.{name}' must be two landmark names, not {pair!r}")
        out[str(name)] = (pair[0], pair[1])
    return out


def _landmarks(entry: Any, where: str) -> Landmarks:
    if not isinstance(entry, Mapping):
        raise ModelError(f"{where}: must be a table")
    unknown = set(entry) - {"segments", "massless_segments", "implement"}
    if unknown:
        raise ModelError(f"{where}: unknown key {sorted(unknown)[0]!r} (allowed: segments, massless_segments, implement)")
    implement = entry.get("implement")
    if implement is not None and not isinstance(implement, str):
        raise ModelError(f"{where}: 'implement' must be a landmark name, not {implement!r}")
    return Landmarks(
        segments=_landmark_pairs(entry.get("segments", {}), where, "segments"),
        massless_segments=_landmark_pairs(entry.get("massless_segments", {}), where, "massless_segments"),
        implement=implement,
    )


def _parent_first(joints: tuple[Joint, ...], root: str, where: str) -> tuple[Joint, ...]:
    """Order joints so that a parent is placed before its children; refuse cycles."""
    placed = {root}
    ordered: list[Joint] = []
    pending = list(joints)
    while pending:
        ready = [j for j in pending if j.parent in placed]
        if not ready:
            j = pending[0]
            raise ModelError(
                f"{where}: joint {j.name!r}: parent {j.parent!r} is not connected to the root {root!r} "
                "(a missing segment, or a cycle)"
            )
        for j in ready:
            if j.child in placed:
                raise ModelError(f"{where}: joint {j.name!r}: segment {j.child!r} already hangs from another joint")
            placed.add(j.child)
            ordered.append(j)
            pending.remove(j)
    return tuple(ordered)


# --- validation ----------------------------------------------------------------------


def _validate(d: ModelDescription, where: str) -> None:
    seg = d.segments
    for s in seg.values():
        w = f"{where}: segment {s.name!r}"
        if not s.mass_kg > 0:
            raise ModelError(f"{w}: mass_kg must be positive, not {s.mass_kg}")
        if not s.inertia_kg_m2 > 0:
            raise ModelError(f"{w}: inertia_kg_m2 must be positive, not {s.inertia_kg_m2}")
        if not s.length_m > 0:
            raise ModelError(f"{w}: length_m must be positive, not {s.length_m}")
        if s.length_inertia not in LENGTH_INERTIA_RULES:
            raise ModelError(f"{w}: length_inertia must be one of {', '.join(LENGTH_INERTIA_RULES)}, "
                             f"not {s.length_inertia!r}")
    if any(s.driven_length for s in seg.values() if s.name != d.root):
        bad = next(s.name for s in seg.values() if s.driven_length and s.name != d.root)
        raise ModelError(f"{where}: segment {bad!r}: only the root may have a driven length")
    ends: dict[str, tuple[str, str]] = {}
    for m in d.massless_segments:
        w = f"{where}: massless_segment {m.name!r}"
        if m.on not in seg:
            raise ModelError(f"{w}: 'on' names {m.on!r}, which is not a segment")
        if m.at not in seg[m.on].points:
            raise ModelError(f"{w}: 'at' names {m.at!r}, which is not a point of segment {m.on!r}")
        if m.on != d.root:
            raise ModelError(f"{w}: a massless segment must sit on the root {d.root!r}")
        for e in m.ends:
            ends[f"{m.name}.{e}"] = (m.name, e)
    names = {j.name for j in d.joints}
    if len(names) != len(d.joints):
        raise ModelError(f"{where}: two joints share a name")
    for j in d.joints:
        w = f"{where}: joint {j.name!r}"
        for role in ("parent", "child"):
            if getattr(j, role) not in seg:
                raise ModelError(f"{w}: {role} {getattr(j, role)!r} is not a segment")
        if j.at in ends:
            owner = next(m for m in d.massless_segments if m.name == ends[j.at][0])
            if owner.on != j.parent:
                raise ModelError(f"{w}: {j.at!r} is an end of a massless segment on {owner.on!r}, not on {j.parent!r}")
        elif j.at not in seg[j.parent].points:
            raise ModelError(f"{w}: 'at' names {j.at!r}, which is neither a point of {j.parent!r} nor a massless segment end")
    hanging = {j.child for j in d.joints} | {d.root}
    for s in seg:
        if s not in hanging:
            raise ModelError(f"{where}: segment {s!r} hangs from no joint")
    hosts = set()
    for wm in d.wobbling_masses:
        w = f"{where}: wobbling_mass {wm.name!r}"
        if wm.segment not in seg:
            raise ModelError(f"{w}: segment {wm.segment!r} is not a segment")
        if wm.segment in hosts:
            raise ModelError(f"{w}: segment {wm.segment!r} already holds a wobbling mass")
        hosts.add(wm.segment)
        if not 0.0 < wm.fraction < 1.0:
            raise ModelError(f"{w}: fraction must lie strictly between 0 and 1, not {wm.fraction}")
        fi = wm.fraction if wm.inertia_fraction is None else wm.inertia_fraction
        if not 0.0 <= fi < 1.0:
            raise ModelError(f"{w}: inertia_fraction must lie in [0, 1), not {fi}")
        if _fixed_inertia(seg[wm.segment], wm) <= 0.0:
            raise ModelError(f"{w}: the fixed part would have a non-positive moment of inertia; move the attachment")
    contact_names = set()
    for c in d.contact_points:
        w = f"{where}: contact_point {c.name!r}"
        if c.name in contact_names:
            raise ModelError(f"{w}: declared twice")
        contact_names.add(c.name)
        if c.segment not in seg:
            raise ModelError(f"{w}: segment {c.segment!r} is not a segment")
        if c.point not in seg[c.segment].points:
            raise ModelError(f"{w}: point {c.point!r} is not a point of segment {c.segment!r}")
    if d.implement is not None:
        imp = d.implement
        w = f"{where}: [implement] {imp.name!r}"
        if not imp.mass_kg > 0:
            raise ModelError(f"{w}: mass_kg must be positive, not {imp.mass_kg}")
        if imp.segment not in seg:
            raise ModelError(f"{w}: segment {imp.segment!r} is not a segment")
        if imp.point not in seg[imp.segment].points:
            raise ModelError(f"{w}: point {imp.point!r} is not a point of segment {imp.segment!r}")
        if imp.stiffness_N_per_m < 0 or imp.damping_N_s_per_m < 0:
            raise ModelError(f"{w}: stiffness and damping must not be negative")
    if not d.gravity_m_per_s2 >= 0:
        raise ModelError(f"{where}: [model] gravity_m_per_s2 must not be negative")
    if d.landmarks is not None:
        w = f"{where}: [landmarks]"
        for kind, declared, names in (("segments", d.landmarks.segments, list(seg)),
                                      ("massless_segments", d.landmarks.massless_segments,
                                       [m.name for m in d.massless_segments])):
            absent = [n for n in names if n not in declared]
            if absent:
                raise ModelError(f"{w}: {kind} gives no landmarks for {absent[0]!r}")
            extra = [n for n in declared if n not in names]
            if extra:
                raise ModelError(f"{w}: {kind} names {extra[0]!r}, which is not one of the model's {kind}")
        if d.landmarks.implement is not None and d.implement is None:
            raise ModelError(f"{w}: 'implement' is given but the model has no [implement]")


def wobbling_split(segment: Segment, wobbling: WobblingMass) -> dict[str, Any]:
    """Split a segment into its fixed part and its wobbling mass (docs/model.md).

    Returns
    -------
    dict
        ``fixed_mass_kg``, ``fixed_com_m``, ``fixed_inertia_kg_m2``, ``wobbling_mass_kg``,
        ``attachment_m``, ``wobbling_inertia_kg_m2``; positions in the segment frame, m.
        With zero wobbling displacement the two parts have exactly the segment's mass,
        mass centre and moment of inertia.
    """
    m = segment.mass_kg
    mw = wobbling.fraction * m
    mf = m - mw
    a = wobbling.attachment_m if wobbling.attachment_m is not None else segment.com_m
    c = segment.com_m
    cf = ((m * c[0] - mw * a[0]) / mf, (m * c[1] - mw * a[1]) / mf)
    fi = wobbling.fraction if wobbling.inertia_fraction is None else wobbling.inertia_fraction
    iw = fi * segment.inertia_kg_m2
    d2w = (a[0] - c[0]) ** 2 + (a[1] - c[1]) ** 2
    d2f = (cf[0] - c[0]) ** 2 + (cf[1] - c[1]) ** 2
    i_fixed = segment.inertia_kg_m2 - iw - mw * d2w - mf * d2f
    return {
        "fixed_mass_kg": mf,
        "fixed_com_m": cf,
        "fixed_inertia_kg_m2": i_fixed,
        "wobbling_mass_kg": mw,
        "attachment_m": a,
        "wobbling_inertia_kg_m2": iw,
    }


def _fixed_inertia(segment: Segment, wobbling: WobblingMass) -> float:
    return wobbling_split(segment, wobbling)["fixed_inertia_kg_m2"]
