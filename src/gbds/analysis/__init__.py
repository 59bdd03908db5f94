"""The analysis layer: what a robot reached and discovered. Reaching errors, alpha shapes and their
Delaunay kernel, the motor-babbling ground truth, the report of a run, and its figures."""
