"""Simulated runs of the 3D robot in MuJoCo: a controller from :mod:`jumpnav.control` stepped by
:class:`jumpnav.sim.stepping.Stepper`, logged and scored (a jump, its robustness trials, walking,
standing, a ``jump.dat`` playback)."""
