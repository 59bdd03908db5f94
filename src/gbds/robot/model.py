"""The kinematics oracle: a URDF robot reduced to the joints being learned, with Pinocchio FK and Jacobians.

``load_robot`` reads a description (built-in, file or example-robot-data), optionally adds the paper's
planar base (two prismatic joints, world-aligned), locks every joint not chosen, and returns a
:class:`Robot` whose configuration ``q`` holds one coordinate per chosen joint, in the model's (depth-first)
order: [m] for prismatic, [rad] for revolute and continuous joints.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gbds._numba import entry
from gbds._typing import FloatArray
from gbds._validation import as_matrix, as_vector
from gbds.exceptions import (
    FrameNotFound,
    InvalidInput,
    JointNotFound,
    NonFiniteError,
    RobotFileError,
    ShapeError,
    UnsupportedRobot,
)
from gbds.robot.descriptions import Description, resolve

__all__ = ["JointInfo", "Robot", "add_planar_base", "load_robot"]


_REVOLUTE = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}
_PRISMATIC = {
    "JointModelPX": (1.0, 0.0, 0.0),
    "JointModelPY": (0.0, 1.0, 0.0),
    "JointModelPZ": (0.0, 0.0, 1.0),
}
_CONTINUOUS = {
    "JointModelRUBX": (1.0, 0.0, 0.0),
    "JointModelRUBY": (0.0, 1.0, 0.0),
    "JointModelRUBZ": (0.0, 0.0, 1.0),
}
_AXES = {"x": 0, "y": 1, "z": 2}
_F64 = np.dtype(np.float64)
#: Joint kinds in the compiled chain of ``fk_batch``.
_KIND_REVOLUTE, _KIND_PRISMATIC = 0, 1


@dataclass(frozen=True)
class JointInfo:
    """One learned joint: its name, ``revolute``/``prismatic``/``continuous``, limits [m] or [rad]."""

    name: str
    type: str
    lower: float
    upper: float


def add_planar_base(
    urdf: str,
    x_range: tuple[float, float] = (-1.5, 1.5),
    y_range: tuple[float, float] = (-1.5, 1.5),
    height: float = 0.0,
) -> str:
    """URDF text with two prismatic joints ``base_x``, ``base_y`` (world-aligned) carrying the root link.

    The same construction as ``robots/coman/planar_base.xacro``, for robots given as plain URDF.
    """
    root = _parse_urdf(urdf)
    children = {j.find("child").get("link") for j in root.iter("joint") if j.find("child") is not None}  # type: ignore[union-attr]
    roots = [link.get("name") for link in root.iter("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise RobotFileError(f"a URDF needs exactly one root link to add a planar base, found {roots}")
    names = {j.get("name") for j in root.iter("joint")}
    if names & {"base_x", "base_y"}:
        raise UnsupportedRobot("the robot already has a joint named base_x or base_y")
    (lo_x, hi_x), (lo_y, hi_y) = x_range, y_range
    if not (lo_x < hi_x and lo_y < hi_y):
        raise InvalidInput(
            f"planar base ranges must be (lower, upper) with lower < upper: {x_range}, {y_range}"
        )
    world, carriage = "gbds_world", "gbds_base_x_link"
    ET.SubElement(root, "link", name=world)
    ET.SubElement(root, "link", name=carriage)
    for name, parent, child, axis, (lo, hi), z in (
        ("base_x", world, carriage, "1 0 0", x_range, 0.0),
        ("base_y", carriage, str(roots[0]), "0 1 0", y_range, height),
    ):
        joint = ET.SubElement(root, "joint", name=name, type="prismatic")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=f"0 0 {z!r}", rpy="0 0 0")
        ET.SubElement(joint, "axis", xyz=axis)
        ET.SubElement(
            joint, "limit", lower=repr(float(lo)), upper=repr(float(hi)), effort="100", velocity="1"
        )
    return ET.tostring(root, encoding="unicode")


def _parse_urdf(urdf: str) -> ET.Element:
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise RobotFileError(f"malformed URDF: {exc}") from None
    if root.tag != "robot":
        raise RobotFileError(f"malformed URDF: the root element is <{root.tag}>, not <robot>")
    return root


def _mimic_joints(root: ET.Element) -> dict[str, str]:
    """Mimic joint name -> the joint it follows."""
    found = {}
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            found[str(joint.get("name"))] = str(mimic.get("joint"))
    return found


@entry
def _chain_positions(
    Q: FloatArray,
    cols: NDArray[np.int64],
    kinds: NDArray[np.int64],
    G: FloatArray,
    P: FloatArray,
    tip: FloatArray,
    out: FloatArray,
) -> None:
    """Positions of the tip for each row of Q, walking the chain from the tip back to the root.

    Joint j (from the root, 0-based) maps a point v of its child frame to its parent frame as
    v <- A v + s B v + (1 - c) C v + p (revolute: A = M.R, B = M.R K, C = M.R K^2, K = skew(axis),
    G[j] = [A; B; C]) or v <- A (v + axis q) + p (prismatic, G[j, 3:6] holding A axis as its first column).
    Continuous joints are revolute here: Q holds their angles.
    """
    n_rows = Q.shape[0]
    n_chain = kinds.shape[0]
    for r in range(n_rows):
        v0, v1, v2 = tip[0], tip[1], tip[2]
        for jj in range(n_chain):
            j = n_chain - 1 - jj
            g = G[j]
            a = Q[r, cols[j]]
            if kinds[j] == 0:
                c = math.cos(a)
                s = math.sin(a)
                k = 1.0 - c
                u0 = (g[0, 0] + s * g[3, 0] + k * g[6, 0]) * v0
                u0 += (g[0, 1] + s * g[3, 1] + k * g[6, 1]) * v1
                u0 += (g[0, 2] + s * g[3, 2] + k * g[6, 2]) * v2
                u1 = (g[1, 0] + s * g[4, 0] + k * g[7, 0]) * v0
                u1 += (g[1, 1] + s * g[4, 1] + k * g[7, 1]) * v1
                u1 += (g[1, 2] + s * g[4, 2] + k * g[7, 2]) * v2
                u2 = (g[2, 0] + s * g[5, 0] + k * g[8, 0]) * v0
                u2 += (g[2, 1] + s * g[5, 1] + k * g[8, 1]) * v1
                u2 += (g[2, 2] + s * g[5, 2] + k * g[8, 2]) * v2
            else:
                u0 = g[0, 0] * v0 + g[0, 1] * v1 + g[0, 2] * v2 + g[3, 0] * a
                u1 = g[1, 0] * v0 + g[1, 1] * v1 + g[1, 2] * v2 + g[4, 0] * a
                u2 = g[2, 0] * v0 + g[2, 1] * v1 + g[2, 2] * v2 + g[5, 0] * a
            v0 = u0 + P[j, 0]
            v1 = u1 + P[j, 1]
            v2 = u2 + P[j, 2]
        out[r, 0] = v0
        out[r, 1] = v1
        out[r, 2] = v2


class Robot:
    """A robot reduced to the learned joints, with the end-effector position as task space.

    ``q`` is (n,) with n = ``n_joints``; task positions x are (k,) with k = ``n_task`` (the chosen
    ``task_axes`` of the end-effector frame's world position [m]).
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
        self._axes = np.array([_AXES[a] for a in task_axes], dtype=np.int64)
        joints: list[JointInfo] = []
        # Pinocchio's q index of each joint's cos for continuous joints, else -1
        self._cos_index: list[int] = []
        self._q_index: list[int] = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            short = jm.shortname()
            if short in _CONTINUOUS:
                joints.append(JointInfo(model.names[j], "continuous", -math.pi, math.pi))
                self._cos_index.append(jm.idx_q)
                self._q_index.append(jm.idx_q + 1)
            else:
                kind = (
                    "prismatic"
                    if short in _PRISMATIC or short == "JointModelPrismaticUnaligned"
                    else "revolute"
                )
                lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
                if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                    raise UnsupportedRobot(
                        f"joint {model.names[j]!r} has no usable limits ({lo}, {hi}): gbds samples "
                        "within joint limits, so every learned revolute or prismatic joint needs finite ones"
                    )
                joints.append(JointInfo(model.names[j], kind, lo, hi))
                self._cos_index.append(-1)
                self._q_index.append(jm.idx_q)
        self.joints: tuple[JointInfo, ...] = tuple(joints)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in joints)
        self.lower: FloatArray = np.array([j.lower for j in joints])
        self.upper: FloatArray = np.array([j.upper for j in joints])
        self.n_joints = len(joints)
        self.n_task = len(task_axes)
        self._direct = all(c < 0 for c in self._cos_index)
        self._q_shape = (self.n_joints,)
        self._all_axes = task_axes == "xyz"
        self.home: FloatArray = self.clip(home)
        self._compile_chain()
        self.home_position: FloatArray = self.fk(self.home)

    # -- configuration ---------------------------------------------------------------------------------
    def to_pinocchio(self, q: ArrayLike) -> FloatArray:
        """Pinocchio's configuration vector (nq,) for q (n,): continuous joints become (cos, sin)."""
        q = as_vector(q, self.n_joints, "q")
        return self._to_pinocchio(q)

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
        """q (n,) or (N, n) clipped to the joint limits."""
        arr = np.asarray(q, dtype=np.float64)
        if arr.shape[-1:] != (self.n_joints,) or arr.ndim > 2:
            raise ShapeError(f"q must have shape ({self.n_joints},) or (N, {self.n_joints}), got {arr.shape}")
        return np.clip(arr, self.lower, self.upper)

    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> FloatArray:
        """n configurations (n, n_joints) drawn uniformly within the joint limits."""
        if n < 0:
            raise InvalidInput(f"the number of samples must be >= 0, got {n}")
        rng = np.random.default_rng(rng)
        return rng.uniform(self.lower, self.upper, size=(int(n), self.n_joints))

    # -- kinematics ------------------------------------------------------------------------------------
    def fk(self, q: ArrayLike) -> FloatArray:
        """End-effector position x = FK(q) (k,) [m] for q (n,), through Pinocchio."""
        # Every step here is timed against bare Pinocchio (scripts/bench_fk.py): a float64 array skips
        # asarray, and fk_unchecked is inlined.
        arr = q if q.__class__ is np.ndarray and q.dtype is _F64 else np.asarray(q, dtype=np.float64)  # type: ignore[union-attr]
        if arr.shape != self._q_shape:
            raise ShapeError(f"q must have shape ({self.n_joints},), got {arr.shape}")
        pin.forwardKinematics(self.model, self.data, arr if self._direct else self._to_pinocchio(arr))
        x = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        if not self._all_axes:
            x = x[self._axes]
        # NaN and inf in q always reach the position (cos, sin and products propagate them): checking the
        # k outputs as Python floats is cheaper than any numpy reduction over the n inputs.
        if not math.isfinite(sum(x.tolist())):
            raise NonFiniteError(f"q holds NaN or inf: {arr}")
        return x

    def fk_unchecked(self, q: FloatArray) -> FloatArray:
        """``fk`` without input checks, for inner loops that already hold a valid float64 (n,) array."""
        pin.forwardKinematics(self.model, self.data, q if self._direct else self._to_pinocchio(q))
        x = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation  # a fresh copy
        return x if self._all_axes else x[self._axes]

    def fk_batch(self, Q: ArrayLike) -> FloatArray:
        """Positions (N, k) [m] for configurations Q (N, n), without a Python loop per row.

        Evaluates the chain of Pinocchio's joint placements from the model (compiled with numba); tests
        hold it equal to ``fk`` and to an independent URDF computation.
        """
        Q = as_matrix(Q, self.n_joints, "Q")
        out = np.empty((Q.shape[0], 3))
        _chain_positions(np.ascontiguousarray(Q), *self._chain, out)
        return out[:, self._axes]

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Positional Jacobian dx/dq (k, n) of the end-effector, LOCAL_WORLD_ALIGNED, through Pinocchio."""
        q = as_vector(q, self.n_joints, "q")
        J = pin.computeFrameJacobian(
            self.model,
            self.data,
            self._to_pinocchio(q),
            self.frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        return np.asarray(J[:3][self._axes])

    def placement(self, q: ArrayLike, frame: str | None = None) -> pin.SE3:
        """Pose of a frame (default: the end-effector) in the world for q (n,)."""
        q = as_vector(q, self.n_joints, "q")
        fid = self.frame_id if frame is None else _frame_id(self.model, frame)
        pin.forwardKinematics(self.model, self.data, self._to_pinocchio(q))
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def frame_names(self) -> list[str]:
        """Names of all frames of the reduced model."""
        return [f.name for f in self.model.frames]

    def info(self) -> dict[str, Any]:
        """A JSON-ready summary: joints, end-effector, home posture and its position."""
        return {
            "robot": self.name,
            "source": str(self.description.source) if self.description.source else None,
            "joints": [
                {"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper} for j in self.joints
            ],
            "end_effector": self.end_effector,
            "task_axes": self.task_axes,
            "home": self.home.tolist(),
            "home_position": self.home_position.tolist(),
        }

    def _compile_chain(self) -> None:
        model = self.model
        frame = model.frames[self.frame_id]
        support = [j for j in model.supports[frame.parentJoint] if j > 0]
        q_col = {j: i for i, j in enumerate(range(1, model.njoints))}
        cols, kinds, G, P = [], [], [], []
        for j in support:
            M = model.jointPlacements[j]
            short = model.joints[j].shortname()
            axis = np.array(
                _REVOLUTE.get(short)
                or _PRISMATIC.get(short)
                or _CONTINUOUS.get(short)
                or _unaligned_axis(model, j)
            )
            axis = axis / np.linalg.norm(axis)
            R = M.rotation
            g = np.zeros((9, 3))
            if short in _PRISMATIC or short == "JointModelPrismaticUnaligned":
                kinds.append(_KIND_PRISMATIC)
                g[0:3] = R
                g[3:6, 0] = R @ axis
            else:
                K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                kinds.append(_KIND_REVOLUTE)
                g[0:3], g[3:6], g[6:9] = R, R @ K, R @ K @ K
            cols.append(q_col[j])
            G.append(g)
            P.append(M.translation)
        self._chain = (
            np.array(cols, dtype=np.int64),
            np.array(kinds, dtype=np.int64),
            np.array(G, dtype=np.float64).reshape(len(cols), 9, 3),
            np.array(P, dtype=np.float64).reshape(len(cols), 3),
            np.array(frame.placement.translation, dtype=np.float64),
        )


def _unaligned_axis(model: pin.Model, j: int) -> tuple[float, float, float]:
    jm = model.joints[j]
    short = jm.shortname()
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return tuple(np.asarray(jm.extract().axis, dtype=float))  # type: ignore[return-value]
    raise UnsupportedRobot(
        f"joint {model.names[j]!r} is a {short.removeprefix('JointModel')} joint; gbds learns 1-DOF joints "
        "(revolute, prismatic, continuous): lock it or choose other joints"
    )


def _joint_value(model: pin.Model, j: int, q: FloatArray) -> float:
    """The angle or displacement of a 1-DOF joint in Pinocchio's configuration q (continuous: atan2)."""
    jm = model.joints[j]
    if jm.shortname() in _CONTINUOUS:
        return math.atan2(q[jm.idx_q + 1], q[jm.idx_q])
    return float(q[jm.idx_q]) if jm.nq == 1 else 0.0


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        raise FrameNotFound(name, [f.name for f in model.frames])
    return int(model.getFrameId(name))


def _default_end_effector(model: pin.Model) -> str:
    """The frame at the end of the longest chain; refuse when several chains tie."""
    parents = {f.parentFrame for f in model.frames}
    leaves = [i for i, f in enumerate(model.frames) if i not in parents and f.type == pin.FrameType.BODY]
    if not leaves:
        raise UnsupportedRobot("the robot has no link to use as end-effector")

    def depth(i: int) -> int:
        return sum(1 for j in model.supports[model.frames[i].parentJoint] if j > 0)

    best = max(depth(i) for i in leaves)
    tied = [i for i in leaves if depth(i) == best]
    if len({model.frames[i].parentJoint for i in tied}) > 1:
        names = ", ".join(model.frames[i].name for i in tied)
        raise UnsupportedRobot(
            f"the robot has several chains of equal length; choose an end-effector: {names}"
        )
    return str(model.frames[tied[0]].name)


def _build_model(urdf: str) -> pin.Model:
    try:
        return pin.buildModelFromXML(urdf)
    except (RuntimeError, ValueError) as exc:
        raise RobotFileError(f"Pinocchio cannot build a model from the URDF: {exc}") from None


def load_robot(
    spec: str | Path = "coman",
    end_effector: str | None = None,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    planar_base: tuple[tuple[float, float], tuple[float, float]] | None = None,
    task_axes: str = "xyz",
    home: ArrayLike | None = None,
    xacro_args: Mapping[str, str] | None = None,
) -> Robot:
    """Load a robot as a kinematics oracle.

    spec: ``"coman"``, a ``.urdf``/``.urdf.xacro`` path, or an example-robot-data name (``gbds robots``).
    end_effector: frame whose position is learned (default: the robot's own, else the tip of its only
    longest chain). joints: the learned joints (default: every 1-DOF joint moving the end-effector, for
    COMAN the paper's nine). locked: values [m, rad] of joints not learned (default: home, else 0).
    planar_base: ((x_lower, x_upper), (y_lower, y_upper)) [m] adds prismatic joints ``base_x``, ``base_y``.
    task_axes: the end-effector coordinates learned, e.g. ``"xyz"`` or ``"xy"`` for a planar arm.
    home: the home posture q_home (n,) [m, rad] (default: the robot's home, else 0 clipped to the limits).
    """
    if not task_axes or any(a not in _AXES for a in task_axes) or len(set(task_axes)) != len(task_axes):
        raise InvalidInput(f"task_axes must be distinct letters of 'xyz', got {task_axes!r}")
    desc = resolve(spec, dict(xacro_args) if xacro_args else None)
    urdf = desc.urdf
    root = _parse_urdf(urdf)
    if planar_base is not None:
        urdf = add_planar_base(urdf, *planar_base)
        root = _parse_urdf(urdf)
    mimic = _mimic_joints(root)
    full = _build_model(urdf)
    joint_names = [full.names[j] for j in range(1, full.njoints)]
    ee = end_effector or desc.end_effector or _default_end_effector(full)
    fid = _frame_id(full, ee)
    support = {j for j in full.supports[full.frames[fid].parentJoint] if j > 0}

    if joints is None:
        chosen_ids = [j for j in sorted(support) if full.joints[j].nv == 1 and full.names[j] not in mimic]
        # The robot's own joint set (COMAN: the paper's nine) wherever all of them move the end-effector.
        if desc.joints is not None and all(full.getJointId(n) in support for n in desc.joints):
            chosen_ids = [full.getJointId(n) for n in desc.joints]
        if planar_base is not None:
            chosen_ids = sorted({*chosen_ids, full.getJointId("base_x"), full.getJointId("base_y")})
    else:
        chosen_ids = []
        for name in joints:
            if not full.existJointName(name):
                raise JointNotFound(name, joint_names)
            j = full.getJointId(name)
            if j not in support:
                raise InvalidInput(f"joint {name!r} does not move the end-effector frame {ee!r}")
            if name in mimic:
                raise UnsupportedRobot(
                    f"joint {name!r} mimics {mimic[name]!r}; learn {mimic[name]!r} instead"
                )
            chosen_ids.append(j)
        if len(set(chosen_ids)) != len(chosen_ids):
            raise InvalidInput(f"joints are listed twice: {list(joints)}")
    if not chosen_ids:
        raise UnsupportedRobot(f"no 1-DOF joint moves the end-effector frame {ee!r}")
    chosen_names = {full.names[j] for j in chosen_ids}
    for name, leader in mimic.items():
        if full.existJointName(name) and full.getJointId(name) in support and leader in chosen_names:
            raise UnsupportedRobot(
                f"joint {name!r} mimics the learned joint {leader!r} and moves {ee!r}; gbds does not model "
                "mimic joints: choose another end-effector or lock both"
            )

    locked = dict(locked or {})
    for name in locked:
        if not full.existJointName(name):
            raise JointNotFound(name, joint_names)
        if name in chosen_names:
            raise InvalidInput(f"joint {name!r} is both learned and locked")
    q_ref = pin.neutral(full)
    for j in range(1, full.njoints):
        name, jm = full.names[j], full.joints[j]
        value = locked.get(name, desc.home.get(name))
        if value is None or name in chosen_names:
            continue
        if jm.nq == 1:
            q_ref[jm.idx_q] = value
        elif jm.shortname() in _CONTINUOUS:
            q_ref[jm.idx_q : jm.idx_q + 2] = (math.cos(value), math.sin(value))
    lock_ids = [j for j in range(1, full.njoints) if j not in set(chosen_ids)]
    locked_values = {
        full.names[j]: _joint_value(full, j, q_ref) for j in lock_ids if full.names[j] not in mimic
    }
    model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
    for j in range(1, model.njoints):
        if model.joints[j].nv != 1:
            _unaligned_axis(model, j)  # raises UnsupportedRobot for multi-DOF joints

    order = [model.names[j] for j in range(1, model.njoints)]
    if home is None:
        home_q = np.array([desc.home.get(name, 0.0) for name in order])
    else:
        home_q = as_vector(home, len(order), "home")
    robot = Robot(desc, model, ee, task_axes, home_q, urdf, locked_values, q_ref)
    if home is not None and not np.array_equal(robot.home, home_q):
        outside = [n for n, v, h in zip(order, home_q, robot.home, strict=True) if v != h]
        raise InvalidInput(f"home posture outside the joint limits for {', '.join(outside)}")
    return robot
