"""The learners by the name a run's config gives as ``learner.kind``, the role's registry
(:class:`~gbds._registry.Registry`).

A learner is an :class:`~gbds.learning.model.InverseModel` (with ``from_state``, which checkpoints, the
report, the learned IK and the model file rebuild it with). Its parameters are its constructor's: those
named as the run's robot facts (``q_home``, ``n_task``) come from the run (:mod:`gbds.runs.context`),
every other one is a key of the config's ``learner`` section, its default the constructor's (or, where the
signature says None, its ``resolve_defaults`` for the task dimension). An installed package adds learners
through entry points of the group ``gbds.learners``.
"""

from __future__ import annotations

from gbds._registry import Registry
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import InverseModel

__all__ = ["DEFAULT_LEARNER", "LEARNERS"]

#: Learners by their name (``config.json``'s ``learner.kind``, ``gbds explore --learner``).
LEARNERS: Registry[InverseModel] = Registry("learner", group="gbds.learners")
LEARNERS.register("llm", LocalLinearMap)
#: The learner of a run whose config does not name one (and of every run and model file made before
#: learners had names).
DEFAULT_LEARNER = "llm"
