"""A 3D virtual fast bowler in MuJoCo whose recordings are the project's bundled data.

Needs the optional extra ``anglesim[reference]`` (mujoco). See docs/reference-bowler.md.
The command is ``anglesim reference build`` (:mod:`anglesim.cli.reference`).
"""

from __future__ import annotations

from .defaults import DEFAULT_SEED, DEFAULT_TRIALS

__all__ = ["DEFAULT_SEED", "DEFAULT_TRIALS", "build_family_member", "build_reference"]


def build_reference(out_dir, seed=None, n_trials=None, draws=None, separation_scale=1.0):  # noqa: ANN001, ANN201
    """Simulate and write the reference trials (see :func:`anglesim.reference.build.build_reference`)."""
    from .build import build_reference as _build

    return _build(out_dir, seed=DEFAULT_SEED if seed is None else seed,
                  n_trials=DEFAULT_TRIALS if n_trials is None else n_trials, draws=draws,
                  separation_scale=separation_scale)


def build_family_member(out_dir, separation_scale, reference_dir=None):  # noqa: ANN001, ANN201
    """The bundled deliveries with the separating pelvis and shoulder-girdle rotations scaled so
    that the projected separations are K times the bundled ones, written to ``out_dir``
    (see :func:`anglesim.reference.build.build_family_member`)."""
    from .build import build_family_member as _member

    return _member(out_dir, separation_scale, reference_dir)
