"""Simulation layer: MuJoCo scenes of the 3D robot, actuation limits, name-based indexing."""
