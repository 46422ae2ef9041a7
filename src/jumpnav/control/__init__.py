"""Controllers: joint PD, the 1 kHz jump controller, the convex-MPC walking controller."""
