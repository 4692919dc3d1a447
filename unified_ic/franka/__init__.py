"""A Franka (Panda, FR3) as the loop owner of the scenario's controller.

Through pylibfranka's torque control (:mod:`~unified_ic.franka.connection`,
:mod:`~unified_ic.franka.loop`), the robot's clock drives the same
:class:`~unified_ic.controllers.arm.ArmController` that ``unified-ic run`` drives; the
adapter adds only what the robot differs in: gravity compensated by the robot, the wrench
from the robot's estimate or a momentum observer (:mod:`~unified_ic.franka.wrench`,
:mod:`~unified_ic.franka.observer`), the checks before anything is sent
(:mod:`~unified_ic.franka.protocol`) and the stop on error. :mod:`~unified_ic.franka.sim`
serves a simulated Franka (franky-sim) with a scenario's table to test it against.
pylibfranka and franky-sim are the optional extra ``unified-ic[franka]``.
"""

__all__ = ["WRENCH_SOURCES"]

#: The choices of ``unified-ic franka --wrench`` (:func:`unified_ic.franka.wrench.wrench_source`).
WRENCH_SOURCES = ("robot", "observer")
