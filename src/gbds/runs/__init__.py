"""The runs layer: a run's configuration and what it builds, the run folder on disk, and the loop."""
