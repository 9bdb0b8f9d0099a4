"""A subject-specific model description from an athlete's Yeadon (1990) measurements.

:func:`athlete_model` takes a model description (by default the bundled
``fast_bowler.toml``) as a *template of structure* (joints, massless segments, wobbling
masses, contact points, implement) and replaces every segment's mass, mass centre, moment
of inertia, length and named points by the planar segments that
:func:`anglesim.recording.inertia.planar_segments` builds from the athlete's 95
measurements. The wobbling-mass fractions are those of
:data:`anglesim.recording.inertia.WOBBLING_MASS_FRACTIONS` (with their source, which is
written into the model's metadata and the header of a written file).

The heel point
--------------
Yeadon's foot is a stack of stadium solids from the ankle level forward; it has no point
behind or below the ankle, but the model's rearfoot carries a ``heel`` contact point.
The rule used here, in the rearfoot's segment frame (origin at the ankle joint centre,
x-axis towards the MTP joint centre, docs/model.md)::

    heel = [-HEEL_BEHIND_FRACTION * L_rearfoot, -0.5 * heel_depth]

* ``along``: behind the ankle by a fraction of the ankle-MTP length. The fraction
  (1/3) is a declared choice, not a published ratio; it places the heel 0.055 m behind
  the ankle for the bundled athlete's 0.165 m rearfoot, where anglesim's 3D reference
  bowler (``anglesim.reference.model.HEEL_BEHIND_M``) has its heel contact.
* ``across``: at the sole, i.e. on the plantar surface of Yeadon's heel stadium, whose
  depth (``Lj6d`` for the left foot, ``Lk6d`` for the right) is measured across the
  foot's long axis and is centred on it.

Both coordinates scale with the athlete. The vertical springs' natural lengths (fitted
parameters) absorb any constant offset of a contact point below its segment, so the rule
mainly matters through the heel's distance behind the ankle (the lever of heel forces).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any

import tomli_w
import yeadon

from anglesim.model.description import ModelDescription, ModelError, description_to_dict, load_model, model_from_dict
from anglesim.model.names import TrialSpec, is_synthetic_spec
from anglesim.model.trial import RecordedTrial
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.recording.inertia import (
    WOBBLING_MASS_FRACTIONS,
    WOBBLING_MASS_SOURCES,
    PlanarSegment,
    load_human,
    planar_segments_from_human,
)

__all__ = [
    "HEEL_BEHIND_FRACTION",
    "athlete_model",
    "bundled_measurements_path",
    "description_to_dict",
    "heel_point",
    "regenerate_bundled_model",
    "select_model",
    "write_model",
]

#: The heel contact point lies behind the ankle joint centre by this fraction of the
#: ankle-MTP (rearfoot) length (module docstring: a declared choice).
HEEL_BEHIND_FRACTION = 1.0 / 3.0

#: The implement's seat on the bowling hand (a named point of the hand segment).
BALL_SEAT = "ball_seat"

#: Foot landmarks that default to their segment's distal joint centre (the MTP over the
#: rearfoot's, the toe over the forefoot's) until a recording places them.
_DISTAL_LANDMARKS = ("mtp_landmark", "toe_landmark")

# Yeadon's heel-depth measurement of each leg (J: left, K: right).
_HEEL_DEPTH_KEY = {"left": "Lj6d", "right": "Lk6d"}

# Significant digits written to a model file: far below measurement error.
_DIGITS = 6


def bundled_measurements_path() -> Path:
    """Path of the bundled athlete's measurement file (``data/athletes/bowler_measurements.txt``)."""
    return Path(str(resources.files("anglesim") / "data" / "athletes" / "bowler_measurements.txt"))


def heel_point(rearfoot_length_m: float, heel_depth_m: float) -> tuple[float, float]:
    """The heel point ``[along, across]`` (m) in the rearfoot frame (module docstring).

    Parameters
    ----------
    rearfoot_length_m : float
        Ankle to MTP joint centre, m.
    heel_depth_m : float
        Yeadon's heel depth (``Lj6d``/``Lk6d``), m.
    """
    return (-HEEL_BEHIND_FRACTION * rearfoot_length_m, -0.5 * heel_depth_m)


def _side(segment_name: str) -> str | None:
    for side in ("left", "right"):
        if segment_name.startswith(side + "_"):
            return side
    return None


def _kind(segment_name: str) -> str:
    side = _side(segment_name)
    return segment_name[len(side) + 1:] if side else segment_name


def _segment_entry(template: Any, planar: PlanarSegment, heel_depth_m: float | None, where: str) -> dict[str, Any]:
    points = {k: list(v) for k, v in planar.points.items()}
    for name in template.points:
        if name in points:
            continue
        if name == "heel" and heel_depth_m is not None:
            points["heel"] = list(heel_point(planar.length_m, heel_depth_m))
        elif name == BALL_SEAT:
            # the paper's seat, at the hand's distal end; a recording's ball marker may move it
            points[BALL_SEAT] = [planar.length_m, 0.0]
        elif name in _DISTAL_LANDMARKS:
            # without a recorded landmark: the segment's distal joint centre (toe, MTP)
            points[name] = [planar.length_m, 0.0]
        else:
            raise ModelError(
                f"{where}: segment {template.name!r}: point {name!r} has no counterpart in the Yeadon "
                f"segment (which gives {sorted(planar.points)}); add a rule for it"
            )
    entry = planar.as_description()
    entry["points"] = points
    if template.driven_length:
        entry["driven_length"] = True
        entry["length_inertia"] = template.length_inertia
    return entry


def _sources_text(kinds: list[str]) -> str:
    sources = {WOBBLING_MASS_SOURCES[k] for k in kinds}
    if len(sources) == 1:
        return f"{', '.join(kinds)}: {sources.pop()}"
    return "; ".join(f"{k}: {WOBBLING_MASS_SOURCES[k]}" for k in kinds)


def _provenance(measurement_file: Path, template_source: str, density_set: str) -> dict[str, Any]:
    kinds = sorted(WOBBLING_MASS_FRACTIONS)
    return {
        "segment_parameters": (
            f"Yeadon (1990) inertia model (yeadon {yeadon.__version__}, {density_set} densities, "
            f"symmetric limbs) of {measurement_file.name}, regrouped by anglesim.recording.inertia"
        ),
        "structure_from": Path(template_source).name,
        "wobbling_mass_fractions": {k: WOBBLING_MASS_FRACTIONS[k] for k in kinds},
        "wobbling_mass_fractions_source": _sources_text(kinds),
        "heel_rule": (
            f"heel = [-{HEEL_BEHIND_FRACTION:.4f} * rearfoot length, -Lj6d/2 (left) or -Lk6d/2 (right)] "
            "in the rearfoot frame (anglesim.recording.athlete)"
        ),
    }


def athlete_model(
    measurement_file: str | PathLike[str],
    template: ModelDescription | str | PathLike[str] | None = None,
    bowling_arm: str = "right",
    *,
    density_set: str = "Dempster",
) -> ModelDescription:
    """The template's model with the segment parameters of one athlete.

    Parameters
    ----------
    measurement_file : path
        The athlete's Yeadon measurement file (95 measurements).
    template : ModelDescription or path, optional
        The structure to keep (joints, massless segments, wobbling masses, contact points,
        implement, driven-length flags). Default: the bundled ``fast_bowler`` description.
    bowling_arm : {"right", "left"}, optional
        The arm split into forearm and hand; must agree with the template's
        ``bowling_arm`` when it declares one.
    density_set : {"Dempster", "Chandler", "Clauser"}, optional
        yeadon's segmental densities.

    Returns
    -------
    ModelDescription
        Validated by ``model_from_dict``. Every segment's ``mass_kg``, ``com_m``,
        ``inertia_kg_m2`` (kg m², about the mass centre), ``length_m`` and points (m) are
        the athlete's; each wobbling mass's ``fraction`` is
        ``WOBBLING_MASS_FRACTIONS[<segment kind>]``; ``metadata`` records the sources.

    Raises
    ------
    ModelError
        A template segment or point with no Yeadon counterpart, a wobbling mass on a
        segment kind without a fraction, or a bowling arm that contradicts the template.
    """
    measurement_file = Path(measurement_file)
    if not isinstance(template, ModelDescription):
        template = load_model(template)
    where = Path(template.source).name
    declared_arm = template.metadata.get("bowling_arm")
    if declared_arm is not None and declared_arm != bowling_arm:
        raise ModelError(f"{where}: the template is for a {declared_arm}-arm bowler, not {bowling_arm}")
    human = load_human(measurement_file, density_set=density_set)
    planar = planar_segments_from_human(human, bowling_arm)

    raw = description_to_dict(template)
    segments = []
    for seg in template.segments.values():
        if seg.name not in planar:
            raise ModelError(f"{where}: segment {seg.name!r} is not one of the Yeadon planar segments {sorted(planar)}")
        side = _side(seg.name)
        depth = float(human.meas[_HEEL_DEPTH_KEY[side]]) if side and _kind(seg.name) == "rearfoot" else None
        segments.append(_segment_entry(seg, planar[seg.name], depth, where))
    raw["segment"] = segments
    for entry in raw.get("wobbling_mass", []):
        kind = _kind(entry["segment"])
        if kind not in WOBBLING_MASS_FRACTIONS:
            raise ModelError(f"{where}: wobbling_mass {entry['name']!r}: no wobbling fraction for a {kind!r} segment")
        entry["fraction"] = float(WOBBLING_MASS_FRACTIONS[kind])
    raw["model"].update(_provenance(measurement_file, template.source, density_set))
    raw["model"]["bowling_arm"] = bowling_arm
    return model_from_dict(raw, source=f"{measurement_file.stem} on {where}")


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.{_DIGITS}g}")
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def _toml_value(value: Any) -> str:
    """One TOML value on one line (tomli_w spreads every array over several lines)."""
    if isinstance(value, bool) or isinstance(value, str):
        return tomli_w.dumps({"v": value}).split("=", 1)[1].strip()
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} to TOML")


def _toml(raw: Mapping[str, Any]) -> str:
    """The model file's TOML: [model], then one [[table]] per entry, in docs/model.md order."""
    lines = ["[model]"] + [f"{k} = {_toml_value(v)}" for k, v in raw["model"].items()]
    for key in ("segment", "massless_segment", "joint", "wobbling_mass", "contact_point"):
        for entry in raw.get(key, []):
            lines += ["", f"[[{key}]]"] + [f"{k} = {_toml_value(v)}" for k, v in entry.items()]
    if "implement" in raw:
        lines += ["", "[implement]"] + [f"{k} = {_toml_value(v)}" for k, v in raw["implement"].items()]
    if "landmarks" in raw:
        landmarks = raw["landmarks"]
        lines += ["", "[landmarks]"] + [f"{k} = {_toml_value(v)}" for k, v in landmarks.items()
                                        if not isinstance(v, dict)]
        for key in ("segments", "massless_segments"):
            if key in landmarks:
                lines += ["", f"[landmarks.{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in landmarks[key].items()]
    return "\n".join(lines) + "\n"


def write_model(description: ModelDescription, path: str | PathLike[str], header: str | None = None) -> Path:
    """Write a description as a TOML model file, with a header saying where the numbers came from.

    Parameters
    ----------
    description : ModelDescription
    path : path
        The file to write (overwritten).
    header : str, optional
        Comment text for the top of the file; default: built from the description's
        metadata (``segment_parameters``, ``wobbling_mass_fractions_source``,
        ``heel_rule``) and a pointer to docs/model.md.

    Returns
    -------
    Path
        The file written. Numbers are rounded to six significant digits; the file reads
        back through ``load_model`` to the same model within that rounding.
    """
    path = Path(path)
    raw = _rounded(description_to_dict(description))
    if header is None:
        meta = description.metadata
        lines = [f"Model description {description.name!r}; conventions (frames, signs, channels): docs/model.md."]
        if "segment_parameters" in meta:
            lines.append(f"Segment parameters: {meta['segment_parameters']}.")
            lines.append(f"Athlete mass {description.athlete_mass_kg:.3f} kg "
                         "(sum of the segments, wobbling masses included).")
            lines.append("Written by anglesim.recording.athlete.write_model; regenerate rather than edit by hand.")
        for key, label in (("wobbling_mass_fractions_source", "Wobbling-mass fractions"), ("heel_rule", "Heel point")):
            if key in meta:
                lines.append(f"{label}: {meta[key]}.")
        for line in meta.get("measured_points", []):
            lines.append(f"Measured on recordings: {line}.")
        header = "\n".join(lines)
    comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    path.write_text(comment + "\n" + _toml(raw), encoding="utf-8")
    return path


def regenerate_bundled_model(path: str | PathLike[str], measurement_file: str | PathLike[str] | None = None,
                             trials: Sequence[RecordedTrial] = ()) -> Path:
    """Write the bundled ``fast_bowler`` structure with the bundled athlete's parameters.

    Parameters
    ----------
    path : path
        Where to write; pass ``src/anglesim/data/models/fast_bowler.toml`` to replace the
        bundled description (its hand-written comments are replaced by the header).
    measurement_file : path, optional
        Default: the bundled ``bowler_measurements.txt``.
    trials : RecordedTrial sequence, optional
        The athlete's recordings, prepared: their ball marker and foot landmarks place
        the ball seat and the contact points (:mod:`anglesim.recording.landmarks`). The
        bundled description is written with the bundled reference recordings
        (``anglesim athlete OUT.toml --recordings reference``).
    """
    measurements = Path(measurement_file) if measurement_file is not None else bundled_measurements_path()
    template = load_model()
    model = athlete_model(measurements, template, bowling_arm=str(template.metadata.get("bowling_arm", "right")))
    if trials:
        model = model_with_landmarks(model, trials)
    return write_model(model, path)


def select_model(
    description: str | PathLike[str] | None = None,
    measurement_file: str | PathLike[str] | None = None,
    specs: Sequence[str | PathLike[str] | TrialSpec] = (),
    bowling_arm: str | None = None,
    *,
    front_foot: str | None = None,
    mass_kg: float | None = None,
    height_m: float | None = None,
) -> ModelDescription:
    """The model a command or a study runs: the one place that chooses it.

    Parameters
    ----------
    description : path, optional
        A model description TOML; when given it is the model (handed as asked).
    measurement_file : path, optional
        The athlete's Yeadon measurement file: without a description, the model is the
        bundled structure with this athlete's segments (:func:`athlete_model`).
    specs : sequence of str or TrialSpec
        The specs of the trials the model is for (:class:`~anglesim.model.names.TrialSpec`):
        the engine's own ``synthetic:K`` trials are made with the bundled bowler, so for
        them alone the athlete does not change the model.
    bowling_arm, front_foot : {"right", "left"}, optional
        The model mirrored for a left-hander (:func:`anglesim.model.handedness.handed`).
    mass_kg, height_m : float, optional
        Without measurements, the bundled body scaled to them (an approximation).

    Returns
    -------
    ModelDescription
        The description, else the athlete's model, else the bundled fast bowler.
    """
    if specs and all(is_synthetic_spec(s) for s in specs):
        return load_model(description)  # the bundled description is the bundled athlete's
    return model_for(measurement_file, model=description, bowling_arm=bowling_arm, front_foot=front_foot,
                     mass_kg=mass_kg, height_m=height_m)


def model_for(measurement_file: str | PathLike[str] | None = None, *, model: str | PathLike[str] | None = None,
              bowling_arm: str | None = None, front_foot: str | None = None, mass_kg: float | None = None,
              height_m: float | None = None) -> ModelDescription:
    """The model description for a recording's options: the athlete's body on the model, handed.

    Parameters
    ----------
    measurement_file : path, optional
        The athlete's Yeadon measurements; with ``mass_kg`` and ``height_m`` instead, the
        bundled set scaled (:mod:`anglesim.recording.body`, an approximation, said so in
        the model's ``body`` metadata); with neither, the bundled athlete.
    model : path, optional
        A model description TOML, used as it is (its own segment parameters), handed as
        asked; without one, the bundled bowler's structure with the athlete's Yeadon
        segments.
    bowling_arm, front_foot : {"left", "right"}, optional
        Mirrored from the model's own by :func:`anglesim.model.handedness.handed`.
    """
    from anglesim.model.handedness import handed
    from anglesim.recording.body import body_for

    body = body_for(measurement_file, mass_kg, height_m)
    if model is not None:
        return handed(load_model(model), bowling_arm, front_foot)
    template = handed(load_model(), bowling_arm, front_foot)
    if body.source == "bundled" and template is not None and bowling_arm in (None, "right") \
            and front_foot in (None, "left"):
        return template  # the bundled description is the bundled athlete's
    arm = str(template.metadata.get("bowling_arm", "right"))
    result = athlete_model(body.measurement_file, template, bowling_arm=arm)
    result.metadata["body"] = body.note
    if body.approximate:
        result.metadata["segment_parameters"] = f"{result.metadata['segment_parameters']} ({body.note})"
    return result
