"""Goal-selection strategies: one module each, one small interface (:class:`Explorer`)."""

from gbds.explorers.active import ActiveDirectionSampling
from gbds.explorers.base import Explorer, Proposal
from gbds.explorers.direction import DirectionSampling
from gbds.explorers.goal_babbling import GoalBabbling

__all__ = ["ActiveDirectionSampling", "DirectionSampling", "Explorer", "GoalBabbling", "Proposal"]
