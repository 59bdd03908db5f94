"""The learned inverse as a tool: ask a run's (or an exported file's) learned map for postures, refine
them, and know whether a target lies in the region the robot explored and how far off the map alone is
expected there."""

from gbds.ik.dls import dls_batch
from gbds.ik.model_file import MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelParts, read_parts, write_model
from gbds.ik.region import ExploredRegion
from gbds.ik.solution import IKSolution
from gbds.ik.solver import REFINE_MODES, LearnedIK
from gbds.ik.trust import MapTrust

__all__ = [
    "MODEL_FORMAT",
    "MODEL_FORMAT_VERSION",
    "REFINE_MODES",
    "ExploredRegion",
    "IKSolution",
    "LearnedIK",
    "MapTrust",
    "ModelParts",
    "dls_batch",
    "read_parts",
    "write_model",
]
