"""Left-handers: a model description mirrored left for right, derived rather than copied.

A planar model is symmetric under a reflection through its plane: a left-arm bowler
landing on the right foot is the right-arm bowler's description with every ``left`` and
``right`` exchanged in the names (segments, joints, parents and children, points of
attachment ``pelvis.left``, contact points, wobbling masses, the implement's segment,
the landmarks of the recording). :func:`mirrored` does exactly that, on the TOML
structure, so nothing is written twice by hand; :func:`handed` gives the description for
any bowling arm and front foot (a right-arm bowler landing on the right foot mirrors the
contact points only).

Only names are exchanged; numbers are not touched (a segment's ``[along, across]``
frame is the same for its mirror image seen from the other side: docs/model.md).
"""

from __future__ import annotations

import re
from typing import Any

from anglesim.model.description import ModelDescription, ModelError, description_to_dict, model_from_dict

__all__ = ["SIDES", "handed", "mirrored", "swap_sides"]

SIDES = ("left", "right")

# A name to mirror is an identifier (no spaces): "left_thigh", "pelvis.left", "right".
_IDENTIFIER = re.compile(r"^[A-Za-z0-9_.]+$")
_SIDE_WORD = re.compile(r"(?<![A-Za-z0-9])(left|right)(?![A-Za-z0-9])")


def swap_sides(value: Any) -> Any:
    """``value`` with ``left`` and ``right`` exchanged in every identifier it holds.

    Works through dicts (keys and values) and lists; strings with spaces (prose, such as
    provenance notes) are left alone.
    """
    if isinstance(value, str):
        if not _IDENTIFIER.match(value):
            return value
        return _SIDE_WORD.sub(lambda m: "right" if m.group(1) == "left" else "left", value)
    if isinstance(value, dict):
        return {swap_sides(k): swap_sides(v) for k, v in value.items()}
    if isinstance(value, list):
        return [swap_sides(v) for v in value]
    if isinstance(value, tuple):
        return tuple(swap_sides(v) for v in value)
    return value


def _side_of(description: ModelDescription, key: str, default: str) -> str:
    side = description.metadata.get(key, default)
    if side not in SIDES:
        raise ModelError(f"{description.source}: [model] {key} must be 'left' or 'right', not {side!r}")
    return side


def mirrored(description: ModelDescription) -> ModelDescription:
    """The description mirrored left for right (module docstring).

    ``bowling_arm`` and ``front_foot`` in ``[model]`` are exchanged with the names, and
    ``mirrored_from`` records the source.
    """
    raw = description_to_dict(description)
    model = raw.pop("model")
    mirror = swap_sides(raw)
    for key in ("bowling_arm", "front_foot"):
        if key in model:
            model[key] = swap_sides(model[key])
    model["mirrored_from"] = str(description.source)
    mirror["model"] = model
    return model_from_dict(mirror, source=f"{description.source} (mirrored)")


def handed(description: ModelDescription, bowling_arm: str | None = None,
           front_foot: str | None = None) -> ModelDescription:
    """The description for a bowling arm and a front foot, derived from ``description``.

    Parameters
    ----------
    description : ModelDescription
        A description declaring ``bowling_arm`` and ``front_foot`` in ``[model]``
        (default right and left).
    bowling_arm, front_foot : {"left", "right"}, optional
        Default: the description's own.

    Returns
    -------
    ModelDescription
        The description itself when nothing changes; mirrored (:func:`mirrored`) when the
        arm changes; with the contact points moved to the other foot (their segment
        names exchanged) when the foot then still differs.
    """
    arm = _side_of(description, "bowling_arm", "right")
    foot = _side_of(description, "front_foot", "left")
    for name, value in (("bowling_arm", bowling_arm), ("front_foot", front_foot)):
        if value is not None and value not in SIDES:
            raise ModelError(f"{name} must be 'left' or 'right', not {value!r}")
    result = description
    if bowling_arm is not None and bowling_arm != arm:
        result = mirrored(result)
        foot = swap_sides(foot)
    if front_foot is not None and front_foot != foot:
        raw = description_to_dict(result)
        for contact in raw.get("contact_point", []):
            contact["segment"] = swap_sides(contact["segment"])
        raw["model"]["front_foot"] = front_foot
        result = model_from_dict(raw, source=f"{result.source} (front foot {front_foot})")
    return result
