"""The kinematics oracle: a URDF robot reduced to the joints being learned, with Pinocchio FK and Jacobians.

A :class:`Robot` (built by :func:`~gbds.robot.loading.load_robot`) holds the reduced Pinocchio model; its
configuration ``q`` holds one coordinate per chosen joint, in the model's (depth-first) order: [m] for
prismatic, [rad] for revolute and continuous joints.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any, NoReturn

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, as_matrix
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.robot.chain import Chain, chain_poses, chain_positions, compile_chain
from gbds.robot.descriptions import Description
from gbds.robot.exact_chain import ExactChain, exact_chain
from gbds.robot.joints import JointInfo, frame_index, learned_joints
from gbds.robot.reach import Reach, beyond_reach, chain_reach
from gbds.robot.task_kernels import task_vector, task_vectors
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE
from gbds.robot.task_spaces import task_space

__all__ = ["Robot"]


_F64 = np.dtype(np.float64)


def _bad_rng(rng: object) -> NoReturn:
    raise InvalidInput(f"rng must be a numpy Generator, a seed (an integer >= 0) or None, got {rng!r}")


class Robot:
    """A robot reduced to the learned joints, with the end-effector's position (and orientation) as task
    space.

    ``q`` is (n,) with n = ``n_joints``; task vectors x are (k,) with k = ``n_task``: the chosen
    ``task_axes`` of the end-effector frame's world position [m], or for a task space with orientation
    the position and the scaled orientation (:class:`~gbds.robot.task_space.TaskSpace`, relative to the
    end-effector's rotation at q_home). Built by :func:`~gbds.robot.loading.load_robot`.

    Args:
        description: where the robot came from, with its defaults.
        model: the reduced Pinocchio model: one joint per learned joint.
        end_effector: the frame whose position is learned.
        task_axes: what is learned of its pose (:func:`~gbds.robot.task_spaces.task_space_class`): letters
            of ``"xyz"`` for its world position, ``"pose"``, or ``"xyz+x"``/``"xyz+y"``/``"xyz+z"``.
        home: the home posture q_home (n,) [m, rad], clipped to the joint limits.
        urdf: the URDF text of the full model (with the planar base, if any).
        locked: values [m, rad] of the joints not learned, by name.
        reference: the full model's configuration (its nq,) at which it was reduced.
        orientation_scale: s [m/rad], the length one radian of orientation weighs in x (orientation
            tasks only).
    """

    def __init__(
        self,
        description: Description,
        model: pin.Model,
        end_effector: str,
        task_axes: str,
        home: FloatArray,
        urdf: str,
        locked: Mapping[str, float],
        reference: FloatArray,
        orientation_scale: float = DEFAULT_ORIENTATION_SCALE,
    ) -> None:
        self.name = description.name
        self.description = description
        self.urdf = urdf
        #: Values [m, rad] of the joints not learned, by name (mimic joints excluded).
        self.locked: dict[str, float] = dict(locked)
        #: The full model's configuration (nq of the URDF's model) at which it was reduced to ``model``:
        #: the locked joints' values. Whoever rebuilds the full model (the viewer's visuals) reduces there.
        self.reference_configuration: FloatArray = np.array(reference, dtype=np.float64)
        self.model = model
        self.data = model.createData()
        self.end_effector = end_effector
        self.frame_id = model.getFrameId(end_effector)
        self.task_axes = task_axes
        joints, self._cos_index, self._q_index = learned_joints(model)
        self.joints: tuple[JointInfo, ...] = tuple(joints)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in joints)
        self.lower: FloatArray = np.array([j.lower for j in joints])
        self.upper: FloatArray = np.array([j.upper for j in joints])
        self.n_joints = len(joints)
        self._direct = all(c < 0 for c in self._cos_index)
        self._q_shape = (self.n_joints,)
        self._all_axes = task_axes == "xyz"
        self.home: FloatArray = self.clip(home)
        self._chain = compile_chain(model, self.frame_id)
        #: The end-effector frame's rotation in its joint's frame (3, 3), as :func:`~gbds.robot.chain.
        #: chain_poses` and :func:`~gbds.robot.exact_chain.exact_rotation` take it; read-only by convention.
        self.tip_rotation: FloatArray = np.array(model.frames[self.frame_id].placement.rotation, order="C")
        #: What is learned of the end-effector's pose; orientations are relative to its rotation at q_home.
        self.task_space = task_space(task_axes, orientation_scale, self.placement(self.home).rotation)
        self.n_task = self.task_space.k
        self._axes = self.task_space.position_index
        # task_vector's arguments after (p, R) but x, with its scratch; None for a space of positions.
        # (Few attributes: past 30 an instance's attribute lookups are slower, and fk's with them.)
        self._pose: tuple[int, IntArray, int, FloatArray, float, FloatArray] | None = None
        if self.task_space.uses_rotation:
            self._pose = (*self.task_space.kernel_arguments, np.empty((3, 3)))
        #: x_home (k,): the task vector at q_home (a pose task's rotation part is zero there).
        self.home_position: FloatArray = self.fk(self.home)

    @property
    def chain(self) -> Chain:
        """The compiled chain of the end-effector, as the kernels of :mod:`gbds.robot.chain` take it.

        Returns:
            The chain (:class:`~gbds.robot.chain.Chain`); read-only by convention (``fk_batch`` uses the
            same arrays).
        """
        return self._chain

    @property
    def orientation_scale(self) -> float:
        """s [m/rad], the length one radian of orientation weighs in x (task spaces with orientation)."""
        return self.task_space.scale

    @functools.cached_property
    def reach(self) -> Reach:
        """The ball that holds every position of the end-effector (:func:`~gbds.robot.reach.chain_reach`).

        Returns:
            Its centre (the first learned joint's origin) [m], radius [m] and that joint's name.
        """
        travel = [max(abs(j.lower), abs(j.upper)) if j.type == "prismatic" else 0.0 for j in self.joints]
        return chain_reach(self.model, self.frame_id, travel)

    def beyond_reach(self, targets: ArrayLike, what: str = "targets") -> str | None:
        """A message on the targets whose position lies beyond :attr:`reach` (no posture reaches them).

        Args:
            targets: task vectors (N, k) (only their position part counts) [m].
            what: what they are, for the message.

        Returns:
            How many lie beyond and how far, or None when none does.
        """
        X = np.asarray(targets, dtype=np.float64).reshape(-1, self.n_task)
        axes = self.task_space.position_index
        return beyond_reach(self.reach, axes, X[:, : len(axes)], what)

    @functools.cached_property
    def exact_chain(self) -> ExactChain | None:
        """FK with Pinocchio's own operations, for the compiled loop; probed on first use, so that a robot
        loaded for anything else pays neither the probe nor its kernels' compilation.

        Returns:
            The chain (:func:`gbds.robot.exact_chain.exact_chain`), or None where it does not reproduce
            Pinocchio's FK bit for bit (the positions, and for a task space with orientation the
            end-effector's rotations too).
        """
        return exact_chain(self.model, self.frame_id, self.home, rotations=self.task_space.uses_rotation)

    # -- configuration ---------------------------------------------------------------------------------
    def to_pinocchio(self, q: ArrayLike) -> FloatArray:
        """Pinocchio's configuration vector for a configuration of the learned joints.

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            The reduced model's configuration (nq,): continuous joints become (cos, sin).
        """
        q = self._checked_q(q)
        return self._to_pinocchio(q)

    def to_pinocchio_unchecked(self, q: FloatArray) -> FloatArray:
        """:meth:`to_pinocchio` without the checks of ``q``, for a caller whose arrays are valid by
        construction (a collision check in a sweep: the checks cost a third of it).

        Args:
            q: the configuration (n,) float64 [m, rad], finite.

        Returns:
            The reduced model's configuration (nq,) (``q`` itself when no joint is continuous).
        """
        return self._to_pinocchio(q)

    def to_pinocchio_batch(self, Q: FloatArray) -> FloatArray:
        """:meth:`to_pinocchio` for many configurations, as Pinocchio's batch functions take them.

        Args:
            Q: configurations (N, n) float64 [m, rad], not checked (the caller's own arrays).

        Returns:
            The reduced model's configurations as columns (nq, N), Fortran order.
        """
        if self._direct:
            return np.asfortranarray(Q.T)
        return np.asfortranarray(np.stack([self._to_pinocchio(q) for q in Q], axis=1))

    def _to_pinocchio(self, q: FloatArray) -> FloatArray:
        if self._direct:
            return q
        out = np.empty(self.model.nq)
        for qi, ci, value in zip(self._q_index, self._cos_index, q, strict=True):
            if ci >= 0:
                out[ci], out[qi] = math.cos(value), math.sin(value)
            else:
                out[qi] = value
        return out

    def clip(self, q: ArrayLike) -> FloatArray:
        """Clip configurations to the joint limits.

        Args:
            q: one configuration (n,) or several (N, n) [m, rad], without NaN (inf is clipped).

        Returns:
            A clipped copy, of q's shape.
        """
        shape = f"({self.n_joints},) or (N, {self.n_joints})"
        try:
            arr = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"q must be a numeric array of shape {shape}: {exc}") from None
        if arr.shape[-1:] != (self.n_joints,) or arr.ndim > 2:
            raise ShapeError(f"q must have shape {shape}, got {arr.shape}")
        if np.isnan(arr).any():
            raise NonFiniteError(f"q holds NaN ({self._where_not_finite(arr)})")
        return np.clip(arr, self.lower, self.upper)

    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> FloatArray:
        """Configurations drawn uniformly within the joint limits.

        Args:
            n: how many, >= 0.
            rng: a generator, or a seed (an integer >= 0) for a new one (None: fresh entropy).

        Returns:
            The configurations (n, n_joints) [m, rad].
        """
        n = as_int(n, "the number of samples", minimum=0)
        if isinstance(rng, bool):
            _bad_rng(rng)
        try:
            gen = np.random.default_rng(rng)
        except (TypeError, ValueError):
            _bad_rng(rng)
        return gen.uniform(self.lower, self.upper, size=(n, self.n_joints))

    def _checked_q(self, q: ArrayLike) -> FloatArray:
        """q as a finite float64 array (n,), or one line saying what is wrong with it."""
        try:
            arr = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"q must be a numeric array of shape ({self.n_joints},): {exc}") from None
        if arr.shape != self._q_shape:
            raise ShapeError(f"q must have shape ({self.n_joints},), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise NonFiniteError(f"q holds NaN or inf ({self._where_not_finite(arr)})")
        return arr

    def _where_not_finite(self, arr: FloatArray) -> str:
        """The joints (and for several configurations the first row) whose values are NaN or inf."""
        bad = ~np.isfinite(arr)
        row = ""
        if arr.ndim == 2:
            first = int(np.flatnonzero(bad.any(axis=1))[0])
            row, bad = f"row {first}, ", bad[first]
        return row + "joints " + ", ".join(n for n, b in zip(self.joint_names, bad, strict=True) if b)

    # -- kinematics ------------------------------------------------------------------------------------
    def fk(self, q: ArrayLike) -> FloatArray:
        """The task vector x = FK(q), through Pinocchio.

        Args:
            q: the configuration (n,) [m, rad], finite.

        Returns:
            x (k,): the end-effector's position [m] (only the task axes), for a task space with orientation
            followed by the scaled orientation (:func:`~gbds.robot.task_kernels.task_vector`).
        """
        # Every step here is timed against bare Pinocchio (scripts/bench_fk.py): a float64 array skips
        # asarray, and fk_unchecked is inlined.
        arr = q if q.__class__ is np.ndarray and q.dtype is _F64 else self._checked_q(q)  # type: ignore[union-attr]
        if arr.shape != self._q_shape:
            raise ShapeError(f"q must have shape ({self.n_joints},), got {arr.shape}")
        pin.forwardKinematics(self.model, self.data, arr if self._direct else self._to_pinocchio(arr))
        x = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        if not self._all_axes:  # (a task space with orientation is not "xyz": "xyz" pays no test for it)
            x = self._task_vector() if self._pose else x[self._axes]
        # NaN and inf in q always reach the position (cos, sin and products propagate them): checking the
        # k outputs as Python floats is cheaper than any numpy reduction over the n inputs.
        if not math.isfinite(sum(x.tolist())):
            raise NonFiniteError(f"q holds NaN or inf ({self._where_not_finite(arr)})")
        return x

    def fk_unchecked(self, q: FloatArray) -> FloatArray:
        """:meth:`fk` without input checks, for inner loops that already hold a valid array.

        Args:
            q: the configuration, a finite float64 array (n,) [m, rad].

        Returns:
            x (k,), a fresh array.
        """
        pin.forwardKinematics(self.model, self.data, q if self._direct else self._to_pinocchio(q))
        x = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation  # a fresh copy
        if self._all_axes:
            return x
        return self._task_vector() if self._pose else x[self._axes]

    def _task_vector(self) -> FloatArray:
        """x (k,) of a task space with orientation, from the end-effector's placement just updated: the
        kernel the compiled loop calls too, on the same translation and rotation, so the same bits."""
        assert self._pose is not None
        placement = self.data.oMf[self.frame_id]
        x = np.empty(self.n_task)
        task_vector(placement.translation, placement.rotation, *self._pose, x)
        return x

    def fk_batch(self, Q: ArrayLike) -> FloatArray:
        """Task vectors for many configurations, without a Python loop per row.

        Evaluates the chain of Pinocchio's joint placements from the model (compiled with numba); tests
        hold it equal to :meth:`fk` (to ~1e-12: the chain is walked in another order) and to an
        independent URDF computation.

        Args:
            Q: configurations (N, n) [m, rad], finite.

        Returns:
            x (N, k): the positions [m] (and the scaled orientations, as :meth:`fk`'s).
        """
        Q = as_matrix(Q, self.n_joints, "Q")
        out = np.empty((Q.shape[0], 3))
        if not self._pose:
            chain_positions(np.ascontiguousarray(Q), self._chain, out)
            return out[:, self._axes]
        rotations = np.empty((Q.shape[0], 3, 3))
        chain_poses(np.ascontiguousarray(Q), self._chain, self.tip_rotation, out, rotations)
        x = np.empty((Q.shape[0], self.n_task))
        task_vectors(out, rotations, *self.task_space.kernel_arguments, x)
        return x

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """The task Jacobian of the end-effector, from Pinocchio's (LOCAL_WORLD_ALIGNED) frame Jacobian.

        Args:
            q: the configuration (n,) [m, rad], finite.

        Returns:
            dx/dq (k, n): [m/rad] for revolute, dimensionless for prismatic columns (the orientation rows
            of a pose or axis task: s times [1] and [1/m]; :meth:`TaskSpace.jacobian
            <gbds.robot.task_space.TaskSpace.jacobian>`).
        """
        q = self._checked_q(q)
        J = pin.computeFrameJacobian(
            self.model,
            self.data,
            self._to_pinocchio(q),
            self.frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        if self._pose:
            # computeFrameJacobian has placed the joints at q already
            placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
            return self.task_space.jacobian(placement, np.asarray(J))
        return np.asarray(J[:3][self._axes])

    def placement(self, q: ArrayLike, frame: str | None = None) -> pin.SE3:
        """The pose of a frame in the world.

        Args:
            q: the configuration (n,) [m, rad], finite.
            frame: a frame of the reduced model (None: the end-effector).

        Returns:
            The frame's placement [m], a copy.
        """
        q = self._checked_q(q)
        fid = self.frame_id if frame is None else frame_index(self.model, frame)
        pin.forwardKinematics(self.model, self.data, self._to_pinocchio(q))
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def frame_names(self) -> list[str]:
        """The names of all frames of the reduced model: the valid end-effectors (``gbds info --frames``).

        Returns:
            The names, in Pinocchio's frame order.
        """
        return [f.name for f in self.model.frames]

    def info(self) -> dict[str, Any]:
        """A JSON-ready summary of the robot.

        Returns:
            The name, source, joints (with limits [m, rad]), end-effector, task axes, the task space (its
            description, the names of x's coordinates, and the orientation scale s [m/rad] when it holds
            an orientation), home posture q_home and its task vector x_home, and the values [m, rad] of
            the joints not learned (``locked``).
        """
        space = self.task_space
        return {
            "robot": self.name,
            "source": str(self.description.source) if self.description.source else None,
            "joints": [
                {"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper} for j in self.joints
            ],
            "end_effector": self.end_effector,
            "task_axes": self.task_axes,
            "task_space": space.describe(),
            "task_coordinates": list(space.coordinate_names),
            **space.record(),
            "home": self.home.tolist(),
            "home_position": self.home_position.tolist(),
            "locked": dict(self.locked),
        }
