"""A ball release time the simulation of a trial can use: inside its simulated phase.

Here, with the trial itself (:class:`anglesim.model.trial.RecordedTrial`), so that the
simulation, the search and the command line check a release time without reaching into
the recording side.
"""

from __future__ import annotations

import numpy as np

from anglesim.model.trial import RecordedTrial

__all__ = ["ReleaseTimeError", "check_release_time"]


class ReleaseTimeError(ValueError):
    """A ball release time outside the trial's simulated phase (:func:`check_release_time`)."""


def check_release_time(trial: RecordedTrial, release_time_s: float, where: str, also: str = "") -> float:
    """Refuse a ball release time the trial's simulation cannot use; return it.

    The admissible times are the simulated phase itself, ``trial.t_start`` (front-foot
    contact) to ``trial.t_end`` (the recorded release plus the ten frames of the ball's
    release velocity): only there does the hand let the ball go while the model is
    simulated, so that its flight, F2 at the release and F4 over the ten frames can be
    measured. F1 and F3 end at the recorded release whatever the release time; a fit
    searches the recorded release plus or minus its bounds' half-width (5 ms in the
    bundled bounds, inside the phase at point rates up to 2 kHz). ``math.inf`` is the
    documented "held throughout" value of the library
    (:class:`anglesim.model.trial.TrialValues`) and is let through.

    Parameters
    ----------
    trial : RecordedTrial
    release_time_s : float
        The release time asked for, s on the trial's clock.
    where : str
        What gave it (``"--release-time"``, a parameter file's table), for the message.
    also : str
        More to say in the message (what the command's search would do).

    Raises
    ------
    ReleaseTimeError
        Naming the value, the trial and the phase.
    """
    t = float(release_time_s)
    if t == np.inf or trial.t_start <= t <= trial.t_end:
        return t
    if np.isnan(t):
        raise ReleaseTimeError(f"{where}: the ball release time of trial {trial.name} is not a number")
    after = int(round((trial.t_end - trial.ball_release_time_s) / trial.frame_interval_s))
    side = "before front-foot contact" if t < trial.t_start else "after the phase ends"
    raise ReleaseTimeError(
        f"{where}: ball release time {t:g} s is outside trial {trial.name}'s simulated phase, "
        f"{trial.t_start:.4f}-{trial.t_end:.4f} s ({side}; the phase runs from front-foot contact to {after} "
        f"frames after the recorded release at {trial.ball_release_time_s:.4f} s): give a release time in the "
        f"phase (s on the recording's clock), where the ball's flight and release velocity can be simulated"
        f"{'; ' + also if also else ''}")
