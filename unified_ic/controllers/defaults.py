"""The controller component's defaults, which are the scenarios' (one source for both).

A controller built by hand with these defaults (:class:`~unified_ic.controllers.ArmController`
and its parts) and one built from a scenario's ``[controller]`` table that leaves the same
keys out are the same object with the same numbers; the scenario schema
(:mod:`unified_ic.scenarios.controller_section`) reads its defaults from here. The module
imports nothing heavy, so the command line's ``--help`` can read it.
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_FORCE_RANGE",
    "DEFAULT_HANDOVER_TIME",
    "DEFAULT_HOLD_TIME",
    "DEFAULT_NULLSPACE_DAMPING",
    "DEFAULT_NULLSPACE_STIFFNESS",
    "DEFAULT_RECOVERY_TIME",
    "DEFAULT_STOP_DURATION",
    "DEFAULT_TORQUE_RANGE",
]

#: The handover's duration [s] at each switch back to impedance (``controller.handover_time``):
#: every torque step of the shipped arms' runs under 1 N m a sample (docs/arm.md); 0 is the
#: paper's switch back, a force jump.
DEFAULT_HANDOVER_TIME = 0.015

#: The null-space posture's stiffness [N m/rad] and damping [N m s/rad] per joint
#: (``controller.nullspace``).
DEFAULT_NULLSPACE_STIFFNESS = 10.0
DEFAULT_NULLSPACE_DAMPING = 1.0

#: The largest |force| [N] and |moment| [N m] on an axis the wrist sensor reports
#: (``sensor.force_range``, ``sensor.torque_range``): a sample beyond them is bad.
DEFAULT_FORCE_RANGE = 1e4
DEFAULT_TORQUE_RANGE = 1e3

#: How long bad wrench samples are replaced by the last good one before the impedance
#: fallback [s], and how long the sensor must be good before the scheduled law returns [s]
#: (``controller.fallback``).
DEFAULT_HOLD_TIME = 0.005
DEFAULT_RECOVERY_TIME = 0.05

#: How long a safe stop holds before the loop ends the motion [s] (``safety.stop_duration``).
DEFAULT_STOP_DURATION = 0.5
