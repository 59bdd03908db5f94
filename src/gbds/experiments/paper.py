"""The paper's numbers (Tables 1-3, the ground-truth volume, Goal Babbling's error) and its Table 3
noise weights, for the reproduction and its side-by-side tables."""

from __future__ import annotations

from typing import Any

__all__ = ["PAPER", "TABLE3_WEIGHTS"]

#: Table 3's noise weight rows [base_x, base_y, 3 torso, 3 shoulder, elbow].
TABLE3_WEIGHTS = (
    (1, 1, 1, 1, 1, 1, 1, 1, 1),
    (0.15, 0.15, 0.5, 0.5, 0.5, 1, 1, 1, 1),
    (0.1, 0.1, 0.5, 0.5, 0.5, 1, 1, 1, 1),
    (0.01, 0.01, 0.5, 0.5, 0.5, 1, 1, 1, 1),
)
#: The paper's numbers, for the side-by-side columns.
PAPER: dict[str, Any] = {
    "ground_truth_m3": 11.5117,
    "table1": {  # samples: (volume m^3, percent, grid45 error m)
        10_000: (0.715, 6.211, 0.377),
        50_000: (2.17, 18.85, 0.0284),
        60_000: (3.18, 27.62, 0.0484),
        100_000: (3.59, 31.816, 0.047),
        1_000_000: (9.338, 81.18, 0.036),
    },
    "goal_babbling_error_m": 0.02,
    "table2": {  # samples: errors on front1, front05, coronal, behind05, behind1 [m]
        10_000: (0.2091, 0.16, 0.17, 0.42, 0.2517),
        50_000: (0.2315, 0.0234, 0.02, 0.074, 0.1256),
        60_000: (0.14, 0.127, 0.03, 0.158, 2.37),
        1_000_000: (0.1020, 0.0123, 0.0181, 1.0625, 7.17),
    },
    "table3": (27.62, 12.5, 10.2, 3.3),
}
