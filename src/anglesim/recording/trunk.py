"""The two-segment trunk: the paper's one-piece head+trunk split at the lumbar joint.

The paper's model has one rigid head+trunk segment. Beside it anglesim ships a model
whose trunk is two segments (SPEC §1, ``fast_bowler_two_segment_trunk.toml``), so that a
study can say which simplification costs more, coincident joint centres or a rigid trunk:

=============  ==================================================================
``lower_trunk``  the pelvis: Yeadon's P (solids s0-s1), from the lumbar joint (the lowest
                 front rib, Ls2) down to the mid-hip; carries the hips' massless segment
``upper_trunk``  the thorax and head: Yeadon's T and C (s2-s7), from the lumbar joint to
                 the top of the head; the root (its orientation is the free coordinate);
                 carries the shoulders' massless segment and, in TM, the driven length
=============  ==================================================================

The two are joined by the ``lumbar`` joint, driven by the recorded angle between the
lumbar -> mid-hip and lumbar -> head-top lines. Both frames start at the lumbar joint, so
TM's driven length scales the thorax and head about it (its inertia as the one-piece
trunk's, ``I0 (L/L0)^2``) and leaves the pelvis rigid. Every other segment, point, contact,
the implement and the structure below the hips and shoulders are the one-piece model's.

The scored trunk angle (F3) stays the mid-hip -> head-top line, ``[model] trunk_line``
(docs/model.md), so that scores compare with the paper's.

Wobbling masses: the one-piece trunk's wobbling mass (the fraction ``f`` of its mass,
:data:`anglesim.recording.inertia.WOBBLING_MASS_FRACTIONS`) is split between the pieces in
proportion to their soft tissue; with no separate soft-tissue figure for pelvis and
thorax, each piece's soft tissue is taken as the same fraction ``f`` of its mass, so each
carries ``f m_piece`` (the split is in proportion to the pieces' masses) and the two add
to the one-piece trunk's ``f m_trunk``. They share the trunk's coefficients (group
``trunk``), each attached at its own piece's mass centre.
"""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any

from anglesim.model.description import ModelDescription, description_to_dict, load_model, model_from_dict
from anglesim.model.segments import segment_groups
from anglesim.recording.inertia import PlanarSegment, load_human, planar_segment

__all__ = ["LUMBAR_LANDMARK", "TWO_SEGMENT_TRUNK", "trunk_pieces", "two_segment_trunk_model"]

#: The recording's landmark at the lumbar joint (the mapping's name for it).
LUMBAR_LANDMARK = "lumbar"

#: The bundled two-segment model's name (``data/models/<name>.toml``).
TWO_SEGMENT_TRUNK = "fast_bowler_two_segment_trunk"


def trunk_pieces(measurement_file: str | PathLike[str], *, density_set: str = "Dempster") -> dict[str, PlanarSegment]:
    """The pelvis (``lower_trunk``) and thorax+head (``upper_trunk``) of an athlete (module docstring).

    Parameters
    ----------
    measurement_file : path
        The athlete's Yeadon measurement file.
    density_set : str, optional
        yeadon's segmental densities.

    Returns
    -------
    dict of str to PlanarSegment
        ``lower_trunk`` (lumbar -> mid-hip; point ``hip_mid``) and ``upper_trunk``
        (lumbar -> head top; points ``lumbar``, ``shoulder_mid``, ``head_top``), in the
        standing posture; masses kg, lengths and points m, inertia about the mass centre
        kg m^2: the groups ``pelvis`` and ``thorax_head`` of
        :func:`anglesim.model.segments.segment_groups`, which partition the one-piece trunk.
    """
    groups = segment_groups(load_human(measurement_file, density_set=density_set))
    pelvis, thorax = groups["pelvis"], groups["thorax_head"]
    lumbar = pelvis.points["lumbar"]
    # both pieces' frames start at the lumbar joint: the pelvis's runs down from it
    lower = planar_segment("lower_trunk", pelvis, (LUMBAR_LANDMARK, "hip_mid"), ("hip_mid",),
                           lumbar, pelvis.points["hip_mid"])
    upper = planar_segment("upper_trunk", thorax, (LUMBAR_LANDMARK, "head_top"), ("lumbar", "shoulder_mid", "head_top"),
                           lumbar, thorax.points["head_top"])
    return {"lower_trunk": lower, "upper_trunk": upper}


def _segment_entry(piece: PlanarSegment, driven: dict[str, Any] | None) -> dict[str, Any]:
    entry = piece.as_description()
    if driven:
        entry.update(driven)
    return entry


def two_segment_trunk_model(one_piece: ModelDescription | None = None,
                            measurement_file: str | PathLike[str] | None = None) -> ModelDescription:
    """The one-piece model with its trunk split at the lumbar joint (module docstring).

    Parameters
    ----------
    one_piece : ModelDescription, optional
        The model to split (default: the bundled ``fast_bowler``): its every other segment,
        joint, contact point, implement and landmark is kept as it is.
    measurement_file : path, optional
        The athlete's Yeadon measurements the pieces are made from (default: the bundled
        athlete's, whose the bundled one-piece model is).

    Returns
    -------
    ModelDescription
        Root ``upper_trunk``; joint ``lumbar`` (``upper_trunk`` -> ``lower_trunk``); the hips'
        massless segment on ``lower_trunk``, the shoulders' on ``upper_trunk``; two trunk
        wobbling masses of the one-piece trunk's fraction; ``[model] trunk_line`` from the
        mid-hip to the head top.
    """
    from anglesim.recording.athlete import bundled_measurements_path

    model = load_model() if one_piece is None else one_piece
    root = model.root
    measurements = Path(measurement_file) if measurement_file is not None else bundled_measurements_path()
    pieces = trunk_pieces(measurements)
    old = model.segments[root]
    raw = description_to_dict(model)
    driven = {"driven_length": True, "length_inertia": old.length_inertia} if old.driven_length else None
    raw["segment"] = ([_segment_entry(pieces["upper_trunk"], driven), _segment_entry(pieces["lower_trunk"], None)]
                      + [s for s in raw["segment"] if s["name"] != root])
    hip_points = {"hip_mid"}
    for m in raw.get("massless_segment", []):
        if m["on"] == root:
            m["on"] = "lower_trunk" if m["at"] in hip_points else "upper_trunk"
    host = {f"{m['name']}.{e}": m["on"] for m in raw.get("massless_segment", []) for e in m["ends"]}
    for j in raw["joint"]:
        if j["parent"] == root:
            j["parent"] = host.get(j["at"], "lower_trunk" if j["at"] in hip_points else "upper_trunk")
    raw["joint"].insert(0, {"name": "lumbar", "parent": "upper_trunk", "child": "lower_trunk", "at": "lumbar"})
    wobbling = []
    for w in raw.get("wobbling_mass", []):
        if w["segment"] != root:
            wobbling.append(w)
            continue
        for piece in ("upper_trunk", "lower_trunk"):
            entry = {k: v for k, v in w.items() if k not in ("attachment_m",)}
            wobbling.append({**entry, "name": f"{piece}_wobbling_mass", "segment": piece})
    raw["wobbling_mass"] = wobbling
    lm = raw["landmarks"]["segments"]
    lm = {"upper_trunk": [LUMBAR_LANDMARK, "head_top"], "lower_trunk": [LUMBAR_LANDMARK, "hip_mid"],
          **{k: v for k, v in lm.items() if k != root}}
    raw["landmarks"]["segments"] = lm
    meta = raw["model"]
    meta["name"] = TWO_SEGMENT_TRUNK
    meta["root"] = "upper_trunk"
    meta["trunk_line"] = ["lower_trunk.hip_mid", "upper_trunk.head_top"]
    meta["structure_from"] = f"{Path(model.source).name}, the trunk split at the lumbar joint by anglesim.recording.trunk"
    meta["trunk_split"] = (
        "lower_trunk = Yeadon P (hip centres to the lowest front rib), upper_trunk = Yeadon T + C (lowest front "
        "rib to the top of the head); the trunk's wobbling mass split in proportion to the pieces' soft tissue, "
        "each taken as the one-piece trunk's fraction of its mass (anglesim.recording.trunk)")
    return model_from_dict(raw, source=f"{TWO_SEGMENT_TRUNK} from {Path(model.source).name}")


def write_two_segment_trunk_model(path: str | PathLike[str]) -> Path:
    """Write the bundled two-segment model (``data/models/fast_bowler_two_segment_trunk.toml``)
    from the bundled one-piece model and athlete; regenerate it rather than edit it by hand.

    Returns
    -------
    Path
        The file written (``anglesim.recording.athlete.write_model``: six significant digits).
    """
    from anglesim.recording.athlete import write_model

    model = two_segment_trunk_model()
    model.metadata.setdefault("measured_points", [])
    header = "\n".join([
        f"Model description {model.name!r}; conventions (frames, signs, channels): docs/model.md.",
        "The bundled fast_bowler.toml with its head+trunk split at the lumbar joint (SPEC §1, issue 19).",
        f"Trunk split: {model.metadata['trunk_split']}.",
        "F3 is scored on the mid-hip -> head-top line ([model] trunk_line), as on the one-piece model.",
        f"Athlete mass {model.athlete_mass_kg:.3f} kg (sum of the segments, wobbling masses included).",
        "Written by anglesim.recording.trunk.write_two_segment_trunk_model; regenerate rather than edit by hand.",
    ])
    return write_model(model, path, header=header)
