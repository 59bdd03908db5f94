"""The experiments layer: the paper's protocols and numbers, sweeps of many runs, tables and figures."""
