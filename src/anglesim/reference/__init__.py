"""A 3D virtual fast bowler in MuJoCo whose recordings are the project's bundled data.

Needs the optional extra ``anglesim[reference]`` (mujoco). See docs/reference-bowler.md.
The command is ``anglesim reference build`` (:mod:`anglesim.cli.reference`).
"""

from __future__ import annotations

from .defaults import DEFAULT_SEED, DEFAULT_TRIALS

__all__ = ["DEFAULT_SEED", "DEFAULT_TRIALS", "build_reference"]


def build_reference(out_dir, seed=None, n_trials=None, draws=None):  # noqa: ANN001, ANN201
    """Simulate and write the reference trials (see :func:`anglesim.reference.build.build_reference`)."""
    from .build import build_reference as _build

    return _build(out_dir, seed=DEFAULT_SEED if seed is None else seed,
                  n_trials=DEFAULT_TRIALS if n_trials is None else n_trials, draws=draws)
