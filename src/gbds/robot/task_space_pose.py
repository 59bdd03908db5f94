"""The pose task space (``"pose"``): x = (p, s r), the world position p [m] and the rotation vector
r = log3(R R_ref^T) [rad] of the end-effector's rotation R relative to R_ref (the home posture's),
scaled by s [m/rad]."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.robot.task_kernels import KIND_POSE
from gbds.robot.task_space_orientation import OrientationSpace

__all__ = ["PoseSpace"]


class PoseSpace(OrientationSpace):
    """x = (p, s log3(R R_ref^T)): the full pose."""

    name = "pose"
    kind = KIND_POSE
    pattern = re.compile("pose")
    syntax = "'pose'"

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """``x y z ox oy oz``: the orientation coordinates are s log3(R R_ref^T) [m], not the world rotation
        vector ``rx ry rz`` [rad] of pose target files (:attr:`target_columns`)."""
        return ("x", "y", "z", "ox", "oy", "oz")

    @property
    def frame_axes(self) -> tuple[int, ...]:
        """All three: a target is a full frame."""
        return (0, 1, 2)

    def rotations(self, X: ArrayLike) -> FloatArray:
        """The end-effector rotations that task vectors stand for.

        Args:
            X: task vectors (N, k).

        Returns:
            R (N, 3, 3) = exp3(r / s) R_ref.
        """
        X = as_matrix(X, self.k, "task vectors")
        return np.array([pin.exp3(x[3:] / self.scale) @ self.reference for x in X]).reshape(-1, 3, 3)

    def angle_errors(self, reached: ArrayLike, targets: ArrayLike) -> FloatArray:
        """The angles of R_reached R_target^T.

        Args:
            reached: poses reached, as task vectors (N, 6).
            targets: the target poses (N, 6).

        Returns:
            |log3(R_reached R_target^T)| (N,) [rad].
        """
        Ra, Rb = self.rotations(reached), self.rotations(targets)
        return np.array([np.linalg.norm(pin.log3(ra @ rb.T)) for ra, rb in zip(Ra, Rb, strict=True)])

    def jacobian(self, placement: pin.SE3, J6: FloatArray) -> FloatArray:
        """dx/dq (k, n): J_v, then s Jlog3(M) M^T J_omega with M = R R_ref^T.

        Args:
            placement: where the end-effector is at q (its rotation R).
            J6: the frame's Jacobian (v; omega) at q, LOCAL_WORLD_ALIGNED (6, n).

        Returns:
            dx/dq (6, n).
        """
        Jv, Jw = J6[:3], J6[3:]
        # M = R R_ref^T moves as dM = [omega]x M = M [M^T omega]x, so d log3(M) = Jlog3(M) M^T omega.
        M = placement.rotation @ self.reference.T
        return np.vstack([Jv, self.scale * (pin.Jlog3(M) @ M.T @ Jw)])

    def frame_directions(self, X: ArrayLike) -> FloatArray:
        """The targets' rotations' columns.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, 3, 3): per target its x, y and z axes in the world.
        """
        return np.transpose(self.rotations(X), (0, 2, 1))

    def frame_quaternions(self, X: ArrayLike) -> FloatArray:
        """The targets' rotations as quaternions.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, 4) (x, y, z, w).
        """
        return np.array([pin.Quaternion(R).coeffs() for R in self.rotations(X)]).reshape(-1, 4)
