"""The viewer layer: meshcat in a browser. The server, the robot's geometry, scene primitives, the live
view of a running exploration and the replay of a run folder. It reads runs, never the loop."""
