"""The robot model: parameters (one TOML file), the planar 7-DOF model, MuJoCo models."""
