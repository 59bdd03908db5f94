"""A run's numbers against its robot's scale: what is orders of magnitude off is likely a mistake.

Lengths (the learner's radius, the explorers' step widths and cells, the noise scale: every parameter
documented in [m]) are compared with the robot's reach (:attr:`Robot.reach <gbds.robot.model.Robot.
reach>`), the noise amplitudes sigma and sigma_delta with the widest joint range, and every target set of
the run (the explorer's own, the learning curve's) with the reach. :func:`explore <gbds.runs.run.explore>`
warns of each finding once, before a new run starts; nothing is refused, since a number that looks wrong
may be an experiment.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from gbds.runs.config import Components
from gbds.runs.sections import EXPLORER, LEARNER, configured, own_targets

__all__ = ["ABOVE", "BELOW", "scale_findings"]

#: A length more than this many reaches, or a noise amplitude more than this many joint ranges, is off.
ABOVE = 10.0
#: A length less than this many reaches is off.
BELOW = 1e-4


def _lengths(components: Components) -> Iterator[tuple[str, float]]:
    """The run's lengths [m] by name: the sections' parameters documented in [m], and the noise scale."""
    config = components.config
    for role, section in ((EXPLORER, config.explorer), (LEARNER, config.learner)):
        for name, parameter in configured(role, str(section[role.key])).items():
            value = section.get(name)
            if isinstance(value, int | float) and not isinstance(value, bool) and "[m]" in parameter.doc:
                yield name, float(value)
    yield "noise_scale", float(config.noise_scale)


def scale_findings(components: Components) -> list[str]:
    """What of a run's numbers is orders of magnitude outside its robot's scale, one message each.

    Args:
        components: the run as built (its config, robot and target sets).

    Returns:
        Messages naming the parameter (or target set) and the robot's reach or joint range; empty when
        nothing is off.
    """
    robot, config = components.robot, components.config
    reach = robot.reach.length
    found = []
    for name, value in _lengths(components):
        if value > ABOVE * reach or 0 < value < BELOW * reach:
            side = "above" if value > reach else "below"
            found.append(
                f"{name} = {value:g} m is orders of magnitude {side} the robot's scale: its reach is "
                f"{reach:.3g} m (from joint {robot.reach.joint!r})"
            )
    ranges = [u - lo for lo, u in zip(robot.lower, robot.upper, strict=True) if math.isfinite(u - lo)]
    widest = max(ranges, default=math.inf)
    for name in ("sigma", "sigma_delta"):
        value = float(getattr(config, name))
        if value > ABOVE * widest:
            found.append(
                f"{name} = {value:g} is orders of magnitude above the joints' ranges (the widest "
                f"{widest:.3g} rad or m): the noise drives every joint to its limits"
            )
    sets: dict[str, Any] = dict(components.eval_sets)
    own = own_targets(config.explorer)
    if own is not None and components.training_targets is not None:
        sets.setdefault(own, components.training_targets)  # the explorer's, if not the curve's too
    for name, targets in sets.items():
        message = robot.beyond_reach(np.asarray(targets), f"targets of {name}")
        if message is not None:
            found.append(message)
    return found
