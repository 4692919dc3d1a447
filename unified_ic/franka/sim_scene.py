"""franky-sim's simulated FR3 with a scenario's table and the robot file's probe.

franky-sim (PyPI) simulates a Franka FR3 in MuJoCo behind the libfranka network protocol.
This module builds its scene for a scenario:

- the robot starts at the robot file's home posture;
- the robot file's tool (a spherical probe) is welded below the hand, at the tool's
  position in the hand frame, with its mass (the client tells the robot this load with
  ``set_load``, so that the robot's gravity compensation includes it, as on a real Franka);
- the scenario's table (:func:`~unified_ic.scenarios.build.scenario_table`) is a static
  box touched through explicit contact pairs (the probe, the hand, the links), whose
  parameters realise its stiffness and damping exactly on each body
  (:mod:`unified_ic.plants.mujoco_contact`), with friction on the elliptic cone; before
  every step the surface takes the properties of the patch under the probe;
- the joints' Coulomb friction and viscous damping are the robot file's, scaled by the
  scenario's ``robot.friction_scale`` (franky-sim's own, from MuJoCo Menagerie, replaced);
  the motors' armature (0.195 and 0.074 kg m^2 reflected rotor inertia) stays: the
  controller's model does not know it, as it does not know a real robot's.

What differs from the project's own MuJoCo world: the arm is franky-sim's MJCF (Menagerie's
FR3 with the Panda hand and fingers held by a PD at 4 cm), and gravity is compensated by
franky-sim's model of the robot, as a Franka does.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

from unified_ic.models.robot import RobotModel
from unified_ic.plants.mujoco_contact import (
    DEFAULT_CONTACT_IMPEDANCE,
    DEFAULT_IMPRATIO,
    direct_solref,
    friction_solref,
    solimp,
)
from unified_ic.plants.table import Table

__all__ = ["PREFIX", "PROBE_BODY", "TABLE_GEOM", "add_scene", "contact_force", "set_surface"]

#: The name prefix franky-sim gives the first robot's bodies and joints.
PREFIX = "robot0_"
#: The probe's body and geom, and the table's geom, in the scene.
PROBE_BODY = "uic_probe"
TABLE_GEOM = "uic_table"
_PROBE_GEOM = "uic_probe_geom"


def _format(values: Any) -> str:
    return " ".join(f"{float(v):.12g}" for v in values)


def add_scene(scene: ET.Element, worldbody: ET.Element, robot: RobotModel, table: Table) -> None:
    """Add the probe (on the first robot's hand) and ``table`` to franky-sim's scene tree
    (before the simulation starts): MuJoCo's elliptic cone and ``impratio``, the pairs."""
    tool = robot.settings.tool
    hand = next(
        (body for body in worldbody.iter("body") if body.get("name") == f"{PREFIX}hand"), None
    )
    if hand is None:  # franky-sim's scene changed
        raise RuntimeError("franky-sim's scene has no hand body to mount the probe on")
    inertia = 0.4 * tool.mass * tool.radius**2
    probe = ET.SubElement(hand, "body", name=PROBE_BODY, pos=_format(tool.position))
    ET.SubElement(
        probe, "inertial", pos="0 0 0", mass=f"{tool.mass:.12g}", diaginertia=_format([inertia] * 3)
    )
    ET.SubElement(
        probe, "geom", name=_PROBE_GEOM, type="sphere", size=f"{tool.radius:.12g}",
        contype="0", conaffinity="0", rgba="0.9 0.5 0.1 1", mass="0",
    )  # fmt: skip
    option = scene.find("option")
    if option is None:
        option = ET.SubElement(scene, "option")
    option.set("cone", "elliptic")
    option.set("impratio", f"{DEFAULT_IMPRATIO:.12g}")
    half = (0.5 * table.size[0], 0.5 * table.size[1], 0.5 * table.thickness)
    ET.SubElement(
        worldbody, "geom", name=TABLE_GEOM, type="box", size=_format(half),
        pos=_format((table.center[0], table.center[1], table.height - half[2])),
        contype="0", conaffinity="0", rgba="0.6 0.45 0.3 1",
    )  # fmt: skip
    contact = scene.find("contact")
    if contact is None:
        contact = ET.SubElement(scene, "contact")
    touching = [_PROBE_GEOM]
    for body in worldbody.iter("body"):  # the arm's collision meshes: named for the pairs
        for index, geom in enumerate(body.findall("geom")):
            if geom.get("class") == "collision" and body.get("name", "").startswith(PREFIX):
                name = geom.get("name") or f"uic_{body.get('name')}_collision_{index}"
                geom.set("name", name)
                touching.append(name)
    for index, name in enumerate(touching):
        ET.SubElement(
            contact, "pair", name=f"uic_pair_{index}", geom1=name, geom2=TABLE_GEOM, condim="3"
        )


def set_surface(model: Any, stiffness: float, damping: float, friction: float) -> None:
    """Every pair with the table takes this surface, realised on its own body
    (:func:`~unified_ic.plants.mujoco_contact.direct_solref` with the body's
    ``body_invweight0``)."""
    bodies = [
        model.geom_bodyid[geom] if geom != _table(model) else model.geom_bodyid[other]
        for geom, other in zip(model.pair_geom1, model.pair_geom2, strict=True)
    ]
    weights = np.array([model.body_invweight0[body, 0] for body in bodies])
    impedance = DEFAULT_CONTACT_IMPEDANCE
    spring, damper = direct_solref(stiffness, damping, weights, impedance)
    model.pair_solref[:, 0], model.pair_solref[:, 1] = spring, damper
    model.pair_solimp[:] = solimp(impedance)
    model.pair_solreffriction[:] = friction_solref(impedance, float(model.opt.timestep))
    model.pair_friction[:, :2] = friction
    model.pair_friction[:, 2:] = 0.0


def _table(model: Any) -> int:
    import mujoco

    return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM))


def contact_force(model: Any, data: Any) -> tuple[float, float]:
    """The table's normal force on the probe [N] after the last step, and the probe's
    penetration [m] (0 without contact)."""
    import mujoco

    table = _table(model)
    probe = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, _PROBE_GEOM))
    force, depth, wrench = 0.0, 0.0, np.zeros(6)
    for index in range(data.ncon):
        contact = data.contact[index]
        if {int(contact.geom1), int(contact.geom2)} == {table, probe}:
            mujoco.mj_contactForce(model, data, index, wrench)
            force += float(wrench[0])
            depth = max(depth, -float(contact.dist))
    return force, depth
