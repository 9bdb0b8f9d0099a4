"""The compiled model: a description and a variant, laid out once for the engine and its readers.

Like MuJoCo's ``MjModel`` beside its XML, a :class:`CompiledModel` is built once from a
:class:`~anglesim.model.description.ModelDescription` and a variant and holds what the
engine, inverse dynamics, the search space, the score and the report all read:

- the **state layout** (:class:`StateLayout`): named slices of the engine's state vector
  ``[Gx, Gy, theta, Gvx, Gvy, thetadot]``, then ``[x, y, vx, vy]`` of each wobbling mass
  centre, then of the ball; and of its force vector (each contact's force, each wobbling
  force on its mass, the force on the ball);
- the **parameter schema** (:class:`~anglesim.model.parameters.ParameterSchema`): every
  shared parameter's name, kind, owner, unit, symbol and column, in the paper's order,
  and the per-trial values;
- the **groups** with their penalty limits: the contact points (the front foot) and each
  wobbling group, every group with a declared limit.

Nothing else spells a parameter name or a state index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from anglesim.model.description import LAW_READINGS, ModelDescription, ModelError, check_variant
from anglesim.model.parameters import WOBBLING_KINDS, ParameterSchema, parameter_schema

#: Entries of the rigid part's state (mass centre, orientation, their rates) and of each
#: free point mass (position and velocity, 2 + 2).
ROOT_STATE, POINT_STATE = 6, 4
#: Entries of one planar force in the engine's force vector.
FORCE = 2


#: Penalty limits where a description declares none (paper: front-foot displacement
#: from first contact; wobbling-mass displacement by group), m. A description declares
#: its own as ``[model] penalty_limits = {foot_vertical_m = ..., foot_horizontal_m = ...,
#: wobbling_m = {<group> = ...}}``.
DEFAULT_PENALTY_LIMITS = {"foot_vertical_m": 0.06, "foot_horizontal_m": 0.09,
                          "wobbling_m": {"shank": 0.045, "thigh": 0.07, "trunk": 0.10}}


@dataclass(frozen=True)
class StateLayout:
    """Where each free coordinate lives in the engine's state and force vectors."""

    n_wobbling: int
    n_contacts: int

    root_position = slice(0, 2)
    root_orientation = 2
    root_velocity = slice(3, 5)
    root_angular_velocity = 5

    def wobbling_position(self, j: int) -> slice:
        """Wobbling mass ``j``'s centre, m (global)."""
        k = ROOT_STATE + POINT_STATE * j
        return slice(k, k + 2)

    def wobbling_velocity(self, j: int) -> slice:
        """Its velocity, m/s."""
        k = ROOT_STATE + POINT_STATE * j + 2
        return slice(k, k + 2)

    @property
    def ball(self) -> int:
        """The first entry of the ball (after every wobbling mass)."""
        return ROOT_STATE + POINT_STATE * self.n_wobbling

    @property
    def ball_position(self) -> slice:
        return slice(self.ball, self.ball + 2)

    @property
    def ball_velocity(self) -> slice:
        return slice(self.ball + 2, self.ball + 4)

    @property
    def size(self) -> int:
        """Entries of the state vector."""
        return self.ball + POINT_STATE

    def contact_force(self, i: int) -> slice:
        """Contact point ``i``'s ground force, N, in the force vector."""
        return slice(FORCE * i, FORCE * i + FORCE)

    def wobbling_force(self, j: int) -> slice:
        """The force on wobbling mass ``j`` from its attachment, N."""
        k = FORCE * (self.n_contacts + j)
        return slice(k, k + FORCE)

    @property
    def ball_force(self) -> slice:
        """The force on the ball from the hand, N."""
        k = FORCE * (self.n_contacts + self.n_wobbling)
        return slice(k, k + FORCE)

    @property
    def n_forces(self) -> int:
        return FORCE * (self.n_contacts + self.n_wobbling + 1)


@dataclass(frozen=True)
class WobblingGroup:
    """Wobbling masses that share their coefficients (paper Eq. 5), and their penalty limit."""

    name: str
    masses: tuple[str, ...]
    displacement_limit_m: float


@dataclass(frozen=True)
class ContactGroup:
    """The contact points (the front foot) and the limits of their displacement from
    first contact, m."""

    points: tuple[str, ...]
    vertical_limit_m: float
    horizontal_limit_m: float


@dataclass(frozen=True)
class PenaltyLimits:
    """What the score's displacement penalties compare with, m.

    Attributes
    ----------
    foot_vertical_m, foot_horizontal_m : float
        A contact point's compression and slide from first contact.
    wobbling : dict wobbling-mass name -> (group, limit in m)
        Every wobbling mass of the model, with its group's limit.
    """

    foot_vertical_m: float
    foot_horizontal_m: float
    wobbling: Mapping[str, tuple[str, float]]


@dataclass(frozen=True)
class CompiledModel:
    """A description and a variant laid out once (module docstring). Build with
    :func:`compile_model`.

    Attributes
    ----------
    description : ModelDescription
    variant : {"PM", "HM", "TM"}
    state : StateLayout
    parameters : ParameterSchema
    contacts : ContactGroup
    wobbling_groups : tuple of WobblingGroup
    wobbling_group_of : tuple of int
        Each wobbling mass's row in the wobbling array.
    wobbling_laws : (n_wobbling,) int array
        Each wobbling mass's reading of Eq. 5 and ``implement_law`` the implement's of
        Eq. 6, as the engine's codes (positions in ``LAW_READINGS``, docs/model.md).
    """

    description: ModelDescription
    variant: str
    state: StateLayout
    parameters: ParameterSchema
    contacts: ContactGroup
    wobbling_groups: tuple[WobblingGroup, ...]
    wobbling_group_of: tuple[int, ...]
    wobbling_laws: np.ndarray
    implement_law: int

    def group_of(self, wobbling_mass: str) -> WobblingGroup:
        """The group of a wobbling mass, by the mass's name."""
        names = [w.name for w in self.description.wobbling_masses]
        return self.wobbling_groups[self.wobbling_group_of[names.index(wobbling_mass)]]

    @property
    def penalty_limits(self) -> PenaltyLimits:
        """The limits of the score's displacement penalties, every wobbling mass included."""
        return PenaltyLimits(self.contacts.vertical_limit_m, self.contacts.horizontal_limit_m,
                             {m: (g.name, g.displacement_limit_m) for g in self.wobbling_groups for m in g.masses})

    def engine_arrays(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """The engine's contact array (a row per point) and wobbling array (a row per
        mass: its group's coefficients) from named shared values."""
        contact, groups = self.parameters.arrays(values)
        return contact, groups[list(self.wobbling_group_of)].reshape(-1, len(WOBBLING_KINDS))


def _limits(description: ModelDescription) -> tuple[ContactGroup, tuple[WobblingGroup, ...]]:
    declared = dict(description.metadata.get("penalty_limits", {}))
    where = f"{description.source or description.name}: [model] penalty_limits"
    unknown = sorted(set(declared) - set(DEFAULT_PENALTY_LIMITS))
    if unknown:
        raise ModelError(f"{where}: unknown key(s) {', '.join(unknown)} "
                         f"(the keys are {', '.join(DEFAULT_PENALTY_LIMITS)})")
    by_group = {**DEFAULT_PENALTY_LIMITS["wobbling_m"], **dict(declared.get("wobbling_m", {}))}

    def limit(value: object, name: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ModelError(f"{where}: {name} must be a positive length in m, not {value!r}")
        return float(value)

    contacts = ContactGroup(
        tuple(c.name for c in description.contact_points),
        limit(declared.get("foot_vertical_m", DEFAULT_PENALTY_LIMITS["foot_vertical_m"]), "foot_vertical_m"),
        limit(declared.get("foot_horizontal_m", DEFAULT_PENALTY_LIMITS["foot_horizontal_m"]), "foot_horizontal_m"),
    )
    groups = []
    for g in description.wobbling_groups():
        if g not in by_group:
            raise ModelError(f"{where}: wobbling group {g!r} has no displacement limit; declare "
                             f"wobbling_m = {{ {g} = <m> }}")
        masses = tuple(w.name for w in description.wobbling_masses if w.group == g)
        groups.append(WobblingGroup(g, masses, limit(by_group[g], f"wobbling_m.{g}")))
    return contacts, tuple(groups)


def compile_model(description: ModelDescription, variant: str) -> CompiledModel:
    """Lay out ``description`` for ``variant`` (module docstring).

    Raises
    ------
    ModelError
        A wobbling group without a penalty limit, or a limit that is not a positive length.
    ValueError
        An unknown variant.
    """
    check_variant(variant)
    contacts, groups = _limits(description)
    names = [g.name for g in groups]
    return CompiledModel(
        description=description, variant=variant,
        state=StateLayout(len(description.wobbling_masses), len(description.contact_points)),
        parameters=parameter_schema(description), contacts=contacts, wobbling_groups=groups,
        wobbling_group_of=tuple(names.index(w.group) for w in description.wobbling_masses),
        wobbling_laws=np.array([LAW_READINGS.index(w.law) for w in description.wobbling_masses], dtype=np.int64),
        implement_law=LAW_READINGS.index(description.implement.law) if description.implement is not None else 0,
    )
