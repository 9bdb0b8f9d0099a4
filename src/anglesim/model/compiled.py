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
  wobbling group, every group with a declared limit;
- the **kernel model** (:class:`KernelModel`, built by :func:`kernel_model`): every constant
  the compiled engine reads, as one immutable tuple of numbers and arrays that numba takes
  as a single argument (MuJoCo's ``MjModel``; the engine's ``KernelData`` is its ``MjData``).

Nothing else spells a parameter name or a state index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, NamedTuple

import numpy as np

from anglesim.model.description import LAW_READINGS, ModelDescription, ModelError, check_variant
from anglesim.model.parameters import WOBBLING_KINDS, ParameterSchema, parameter_schema

#: Entries of the rigid part's state (mass centre, orientation, their rates) and of each
#: free point mass (position and velocity, 2 + 2).
ROOT_STATE, POINT_STATE = 6, 4
#: The rigid part's entries: its mass centre (x, y), the root's orientation, their rates.
GX, GY, THETA, GVX, GVY, OMEGA = range(ROOT_STATE)
#: A point mass's entries from its first (:attr:`KernelModel.wobbling_state`, ``ball_state``).
PX, PY, PVX, PVY = range(POINT_STATE)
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

    root_position = slice(GX, GY + 1)
    root_orientation = THETA
    root_velocity = slice(GVX, GVY + 1)
    root_angular_velocity = OMEGA

    def wobbling(self, j: int) -> int:
        """The first entry of wobbling mass ``j``."""
        return ROOT_STATE + POINT_STATE * j

    def wobbling_position(self, j: int) -> slice:
        """Wobbling mass ``j``'s centre, m (global)."""
        k = self.wobbling(j) + PX
        return slice(k, k + 2)

    def wobbling_velocity(self, j: int) -> slice:
        """Its velocity, m/s."""
        k = self.wobbling(j) + PVX
        return slice(k, k + 2)

    @property
    def ball(self) -> int:
        """The first entry of the ball (after every wobbling mass)."""
        return ROOT_STATE + POINT_STATE * self.n_wobbling

    @property
    def ball_position(self) -> slice:
        return slice(self.ball + PX, self.ball + PY + 1)

    @property
    def ball_velocity(self) -> slice:
        return slice(self.ball + PVX, self.ball + PVY + 1)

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

    def engine_arrays(self, values: Mapping[str, float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The engine's contact array (a row per point, columns ``CONTACT_KINDS``) and
        wobbling array (a row per mass: its group's coefficients) from named shared values
        or the shared vector (:meth:`ParameterSchema.vector`)."""
        v = values if isinstance(values, np.ndarray) else self.parameters.vector(values)
        wobbling = self.parameters.wobbling_index[list(self.wobbling_group_of)].reshape(-1, len(WOBBLING_KINDS))
        return v[self.parameters.contact_index], v[wobbling]


class KernelModel(NamedTuple):
    """Every constant the compiled engine reads, for one model variant (SI units).

    Immutable and shared by every run of the variant, on any thread: numba takes it as
    one argument (a named tuple of numbers and arrays compiles and caches like plain
    arguments). A run's parameter set is not here but in its data, as the shared vector
    in the schema's order; the index arrays say where each law's coefficient is in it.
    A new constant of a law is one field here (and its value in :func:`kernel_model`).

    Attributes
    ----------
    gravity : float
        m/s².
    rigid_mass, total_mass : float
        The rigid part (segments less their wobbling masses) and the athlete, kg.
    wobbling_mass : (n_wobbling,) float array
        kg.
    wobbling_law : (n_wobbling,) int array
        Each mass's reading of Eq. 5 (``anglesim.simulation.laws.RADIAL``, ``VECTOR``).
    wobbling_state, wobbling_force : (n_wobbling,) int arrays
        Each mass's first entry in the state vector and in the force vector.
    wobbling_parameter : (n_wobbling, len(WOBBLING_KINDS)) int array
        Where its group's coefficients are in the shared vector (columns ``S5, D6``).
    contact_parameter : (n_contacts, len(CONTACT_KINDS)) int array
        Where each contact point's coefficients are in the shared vector (columns
        ``S1, D2, S3, D4, L0``); contact ``i``'s force is at ``FORCE * i``.
    ball_state, ball_force : int
        The implement's first entry in the state and force vectors.
    ball_mass, ball_stiffness, ball_damping : float
        The implement's mass (kg; 1 for the massless dummy of a model without one, which
        feels no force), s7 (N/m) and d8 (N s/m) of Eq. 6.
    ball_law : int
        Its reading of Eq. 6.
    """

    gravity: float
    rigid_mass: float
    total_mass: float
    wobbling_mass: np.ndarray
    wobbling_law: np.ndarray
    wobbling_state: np.ndarray
    wobbling_force: np.ndarray
    wobbling_parameter: np.ndarray
    contact_parameter: np.ndarray
    ball_state: int
    ball_force: int
    ball_mass: float
    ball_stiffness: float
    ball_damping: float
    ball_law: int


def wobbling_masses_kg(description: ModelDescription) -> np.ndarray:
    """Each wobbling mass, kg (its segment's mass times its fraction)."""
    return np.array([description.segments[w.segment].mass_kg * w.fraction for w in description.wobbling_masses])


def kernel_model(compiled: CompiledModel, rigid_mass_kg: float) -> KernelModel:
    """The engine's constants for ``compiled`` (:class:`KernelModel`); ``rigid_mass_kg``
    is the rigid part's mass of the variant (``anglesim.simulation.kinematics.Shape``)."""
    d = compiled.description
    at = compiled.state
    imp = d.implement
    wobbling_mass = wobbling_masses_kg(d)
    return KernelModel(
        gravity=float(d.gravity_m_per_s2), rigid_mass=float(rigid_mass_kg),
        total_mass=float(rigid_mass_kg + wobbling_mass.sum()), wobbling_mass=wobbling_mass,
        wobbling_law=compiled.wobbling_laws,
        wobbling_state=np.array([at.wobbling(j) for j in range(at.n_wobbling)], dtype=np.int64),
        wobbling_force=np.array([at.wobbling_force(j).start for j in range(at.n_wobbling)], dtype=np.int64),
        wobbling_parameter=compiled.parameters.wobbling_index[list(compiled.wobbling_group_of)].reshape(
            -1, len(WOBBLING_KINDS)),
        contact_parameter=compiled.parameters.contact_index,
        ball_state=at.ball, ball_force=at.ball_force.start,
        ball_mass=float(imp.mass_kg) if imp is not None else 1.0,
        ball_stiffness=float(imp.stiffness_N_per_m) if imp is not None else 0.0,
        ball_damping=float(imp.damping_N_s_per_m) if imp is not None else 0.0,
        ball_law=compiled.implement_law,
    )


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
