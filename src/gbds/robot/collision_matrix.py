"""The allowed-collision matrix: which pairs of the robot's links are checked, and why the others are not.

The rules of MoveIt's setup assistant, in this order (the first that applies names the reason):

- ``rigid``: the two links never move relative to each other: they are joined through fixed joints or
  joints gbds locked, so the reduced model carries both on one joint (in collision in every posture or
  in none: what sampling would find, without sampling).
- ``adjacent``: the links are the parent and child of one URDF joint, or are joined through links without
  collision geometry (COMAN's DWS carries none: DWL and DWYTorso on either side of it are adjacent).
- ``srdf``: the description's SRDF disables the pair (read by Pinocchio's ``removeCollisionPairs``).
- ``default``: in collision at the robot's home posture.
- ``always``: in collision in every one of the random postures.
- ``never``: in collision in none of them.

Every other pair is ``enabled``: checked. The random postures are drawn uniformly within the joint limits
from a seeded generator, so a matrix is a function of the robot, the sample count and the seed. The
matrix is plain arrays (:meth:`CollisionMatrix.arrays`) so that it can be stored and the checker rebuilt
from it without sampling again (:meth:`CollisionMatrix.from_arrays`).
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds._validation import as_int
from gbds.exceptions import InvalidInput, RobotFileError, ShapeError
from gbds.robot.geometry import collision_data
from gbds.robot.model import Robot

__all__ = ["DEFAULT_SAMPLES", "REASONS", "CollisionMatrix", "build_matrix", "link_pairs", "links_of"]

#: The random postures of the ``always`` and ``never`` rules. A pair in collision in a fraction p of the
#: joint space is wrongly called ``never`` with probability (1 - p)^N: with N = 10000 (MoveIt's default)
#: a pair colliding in 0.03 % of the postures is missed with probability 5 %. Pairs settle early (once a
#: pair has been seen both in and out of collision it is not checked again), so the cost is about N
#: checks of the pairs that never collide: about 1 s for COMAN and 0.5 s for panda, once per robot (the
#: matrix is stored with a run and read back; docs/collisions.md).
DEFAULT_SAMPLES = 10_000
#: The reason codes of the matrix, by index: 0 is checked, every other code a reason not to check.
REASONS = ("enabled", "rigid", "adjacent", "srdf", "default", "always", "never")
_CODE = {name: i for i, name in enumerate(REASONS)}


@dataclass(frozen=True, eq=False)  # arrays: compare arrays() instead
class CollisionMatrix:
    """Every pair of links with collision geometry, and whether it is checked.

    Attributes:
        pairs: (P, 2) link names, each row sorted, rows sorted.
        reasons: (P,) int8 codes into :data:`REASONS` (0: checked).
        samples: the random postures the ``always``/``never`` rules used (0: not applied).
        seed: the seed of their generator.
    """

    pairs: NDArray[np.str_]
    reasons: NDArray[np.int8]
    samples: int
    seed: int

    def enabled(self) -> list[tuple[str, str]]:
        """The pairs that are checked.

        Returns:
            (link, link) name pairs, sorted.
        """
        return [(str(a), str(b)) for (a, b), r in zip(self.pairs, self.reasons, strict=True) if r == 0]

    def counts(self) -> dict[str, int]:
        """How many pairs each reason holds.

        Returns:
            Reason name -> number of link pairs, for every reason of :data:`REASONS`.
        """
        return {name: int(np.count_nonzero(self.reasons == i)) for i, name in enumerate(REASONS)}

    def reason(self, a: str, b: str) -> str:
        """Why a pair of links is (not) checked.

        Args:
            a: a link name.
            b: another link name.

        Returns:
            The reason's name (``enabled`` if it is checked).
        """
        hit = np.flatnonzero((self.pairs[:, 0] == min(a, b)) & (self.pairs[:, 1] == max(a, b)))
        if hit.size == 0:
            raise InvalidInput(f"no pair of links {a!r}, {b!r} with collision geometry in the matrix")
        return REASONS[int(self.reasons[hit[0]])]

    def arrays(self) -> dict[str, NDArray[np.generic]]:
        """The matrix as arrays, for ``np.savez`` or a run folder.

        Returns:
            ``pairs`` (P, 2) str, ``reasons`` (P,) int8, ``samples`` and ``seed`` as 0-d int64 arrays.
        """
        return {
            "pairs": self.pairs.copy(),
            "reasons": self.reasons.copy(),
            "samples": np.array(self.samples, dtype=np.int64),
            "seed": np.array(self.seed, dtype=np.int64),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, object]) -> CollisionMatrix:
        """The matrix :meth:`arrays` wrote, checked.

        Args:
            arrays: ``pairs``, ``reasons``, ``samples`` and ``seed`` (an ``np.load`` result will do).

        Returns:
            The matrix.

        Raises:
            InvalidInput: a key is missing, or an array has the wrong shape or an unknown reason code.
        """
        missing = [k for k in ("pairs", "reasons", "samples", "seed") if k not in arrays]
        if missing:
            raise InvalidInput(f"a collision matrix needs {', '.join(missing)}")
        pairs = np.asarray(arrays["pairs"]).astype(np.str_)
        reasons = np.asarray(arrays["reasons"])
        if pairs.ndim != 2 or pairs.shape[1] != 2 or reasons.shape != (pairs.shape[0],):
            raise ShapeError(f"collision matrix: pairs {pairs.shape} must be (P, 2), reasons (P,)")
        if reasons.size and (reasons.min() < 0 or reasons.max() >= len(REASONS)):
            raise InvalidInput(f"collision matrix: reason codes must be 0..{len(REASONS) - 1}")
        samples = as_int(np.asarray(arrays["samples"]).item(), "samples", minimum=0)
        seed = as_int(np.asarray(arrays["seed"]).item(), "seed", minimum=0)
        return cls(pairs, reasons.astype(np.int8), samples, seed)


def links_of(model: pin.Model, geometry: pin.GeometryModel) -> dict[str, int]:
    """The links that carry collision geometry, and the body (joint) that moves each.

    Args:
        model: the reduced model.
        geometry: its collision geometry.

    Returns:
        Link name -> the index of its joint in ``model`` (0: fixed to the world), in geometry order.
    """
    return {model.frames[g.parentFrame].name: int(g.parentJoint) for g in geometry.geometryObjects}


def link_pairs(model: pin.Model, geometry: pin.GeometryModel) -> dict[tuple[str, str], list[tuple[int, int]]]:
    """The geometry pairs between two links, for every pair of links.

    Args:
        model: the reduced model.
        geometry: its collision geometry (no pairs needed).

    Returns:
        (link, link) sorted -> the pairs of indices into ``geometry.geometryObjects`` (a geometry of each);
        in sorted order of the link pairs.
    """
    names = [model.frames[g.parentFrame].name for g in geometry.geometryObjects]
    out: dict[tuple[str, str], list[tuple[int, int]]] = {}
    for i, j in itertools.combinations(range(len(names)), 2):
        if names[i] != names[j]:
            out.setdefault((min(names[i], names[j]), max(names[i], names[j])), []).append((i, j))
    return dict(sorted(out.items()))


def _adjacent_links(urdf: str, links: set[str]) -> set[tuple[str, str]]:
    """Pairs of links (sorted) that are the parent and child of one URDF joint, a link without geometry
    passing adjacency on to its neighbours (as MoveIt's setup assistant does)."""
    neighbours: dict[str, set[str]] = {}
    for joint in ET.fromstring(urdf).findall("joint"):  # not the <joint> of a <transmission>
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            a, b = str(parent.get("link")), str(child.get("link"))
            neighbours.setdefault(a, set()).add(b)
            neighbours.setdefault(b, set()).add(a)
    adjacent = set()
    for start in links:
        seen, frontier = {start}, [start]
        while frontier:
            for n in neighbours.get(frontier.pop(), set()) - seen:
                seen.add(n)
                if n in links:
                    adjacent.add((min(start, n), max(start, n)))
                else:
                    frontier.append(n)
    return adjacent


def _srdf_disabled(robot: Robot, model: pin.Model, geometry: pin.GeometryModel) -> set[tuple[str, str]]:
    """The link pairs the description's SRDF disables: those Pinocchio's parser removes entirely."""
    if robot.description.srdf is None:
        return set()
    probe = geometry.copy()
    probe.addAllCollisionPairs()
    try:
        pin.removeCollisionPairs(model, probe, str(robot.description.srdf), False)
    except (RuntimeError, ValueError) as exc:
        srdf = robot.description.srdf
        raise RobotFileError(f"{srdf}: its disabled collisions cannot be read ({exc})") from None
    name = [model.frames[g.parentFrame].name for g in probe.geometryObjects]
    kept = {tuple(sorted((name[p.first], name[p.second]))) for p in probe.collisionPairs}
    return {pair for pair in link_pairs(model, geometry) if pair not in kept}


def _sampled_reasons(
    robot: Robot,
    model: pin.Model,
    geometry: pin.GeometryModel,
    candidates: dict[tuple[str, str], list[tuple[int, int]]],
    samples: int,
    seed: int,
) -> dict[tuple[str, str], str]:
    """``default``, ``always`` or ``never`` for the candidate pairs that earn one."""
    probe = geometry.copy()
    keys = list(candidates)
    rows: list[list[int]] = []  # per link pair, its rows in probe.collisionPairs
    for key in keys:
        start = len(probe.collisionPairs)
        rows.append(list(range(start, start + len(candidates[key]))))
        for i, j in candidates[key]:
            probe.addCollisionPair(pin.CollisionPair(i, j))
    data, gdata = model.createData(), collision_data(probe)

    def hits(q: NDArray[np.float64], live: list[int]) -> list[bool]:
        pin.computeCollisions(model, data, probe, gdata, robot.to_pinocchio(q), False)
        return [any(gdata.collisionResults[r].isCollision() for r in rows[k]) for k in live]

    def settle(done: list[int]) -> None:  # no need to check these pairs again
        for k in done:
            for r in rows[k]:
                gdata.deactivateCollisionPair(r)

    everything = list(range(len(keys)))
    at_home = [k for k, hit in zip(everything, hits(robot.home, everything), strict=True) if hit]
    settle(at_home)
    reasons = {keys[k]: "default" for k in at_home}
    live = [k for k in everything if k not in at_home]
    seen_in = dict.fromkeys(live, False)
    seen_out = dict.fromkeys(live, False)
    for q in robot.sample(samples, np.random.default_rng(seed)):
        if not live:
            break
        for k, hit in zip(live, hits(q, live), strict=True):
            seen_in[k] |= hit
            seen_out[k] |= not hit
        settled = [k for k in live if seen_in[k] and seen_out[k]]  # checked, whatever the rest says
        settle(settled)
        live = [k for k in live if k not in settled]
    reasons.update({keys[k]: "always" if seen_in[k] else "never" for k in live})
    return reasons


def build_matrix(
    robot: Robot, model: pin.Model, geometry: pin.GeometryModel, samples: int, seed: int
) -> CollisionMatrix:
    """The collision matrix of a robot's collision geometry (the module's rules).

    Args:
        robot: the robot (its home posture, joint limits and SRDF).
        model: its reduced model, as :func:`~gbds.robot.geometry.reduced_geometry` returns it.
        geometry: the collision geometry on it.
        samples: random postures for the ``always``/``never`` rules, >= 0 (0: neither rule, nor
            ``default``: only the rules that need no posture).
        seed: the seed of their generator, >= 0.

    Returns:
        The matrix, over every pair of links with geometry.
    """
    samples = as_int(samples, "samples", minimum=0)
    seed = as_int(seed, "seed", minimum=0)
    body = links_of(model, geometry)
    pairs = link_pairs(model, geometry)
    adjacent = _adjacent_links(robot.urdf, set(body))
    srdf = _srdf_disabled(robot, model, geometry)
    reasons: dict[tuple[str, str], str] = {}
    for a, b in pairs:
        if body[a] == body[b]:
            reasons[(a, b)] = "rigid"
        elif (a, b) in adjacent:
            reasons[(a, b)] = "adjacent"
        elif (a, b) in srdf:
            reasons[(a, b)] = "srdf"
    if samples:
        candidates = {key: geoms for key, geoms in pairs.items() if key not in reasons}
        reasons.update(_sampled_reasons(robot, model, geometry, candidates, samples, seed))
    keys = list(pairs)
    return CollisionMatrix(
        np.array(keys, dtype=np.str_).reshape(len(keys), 2),
        np.array([_CODE[reasons.get(k, "enabled")] for k in keys], dtype=np.int8),
        samples,
        seed,
    )
