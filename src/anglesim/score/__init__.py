"""A simulation becomes a score: the paper's Eq. 7 and its penalties (SPEC §5)."""

from anglesim.score.score import TrialScore, combine, score_trial

__all__ = ["TrialScore", "combine", "score_trial"]
