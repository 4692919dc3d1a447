"""The arm and the table as one MuJoCo model, built from the robot's derived URDF.

The derived URDF (:mod:`unified_ic.robots.urdf`: absolute mesh paths, locked joints fixed,
the probe) is what Pinocchio and PyBullet load too. For MuJoCo it is prepared so:

- the ``<visual>`` elements are dropped (MuJoCo has no DAE decoder; they take no part in
  the physics); collision meshes in formats MuJoCo cannot read (the Kinova's COLLADA
  ``.dae``) are converted to STL with trimesh into the cache folder;
- ``<mujoco><compiler fusestatic="false" .../>``: links on fixed joints stay bodies (the
  probe, whose mount carries the wrist sensor); the base is fixed;
- the joint damping, friction and armature MuJoCo imports from ``<dynamics>`` are replaced by
  the robot file's friction model: Coulomb friction as ``frictionloss`` (made as hard as the
  step allows: impedance 0.9999, a dead-beat reference), viscous friction added to the
  torque by the world, as on PyBullet;
- the arm does not collide with itself (as on PyBullet); every collision geom of the arm
  touches the table through an explicit contact pair, whose parameters the world sets before
  each step (:mod:`unified_ic.plants.mujoco_contact`).
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from unified_ic.data import cache_folder
from unified_ic.plants.base import GRAVITY
from unified_ic.plants.table import Table
from unified_ic.robots.settings import SettingsFileError
from unified_ic.validation import FloatArray

__all__ = ["MujocoLoadError", "MujocoScene", "build_scene", "prepared_urdf", "wrench_at"]

#: Mesh files MuJoCo reads itself; other collision meshes are converted to STL.
READABLE_MESHES = (".stl", ".obj", ".msh")
#: The joints' Coulomb friction constraint: MuJoCo's largest impedance ...
JOINT_FRICTION_IMPEDANCE = 0.9999
#: ... and a reference time constant of this many steps (2: MuJoCo's smallest, dead-beat).
JOINT_FRICTION_STEPS = 2.0


class MujocoLoadError(SettingsFileError):
    """MuJoCo cannot load a robot's URDF (or convert one of its meshes)."""


def _mesh_for_mujoco(source: Path, mesh: Path) -> Path:
    """``mesh`` itself if MuJoCo reads it, else its STL conversion in the cache folder
    (named by a hash of its content; written atomically, kept for the next runs)."""
    if mesh.suffix.lower() in READABLE_MESHES:
        return mesh
    digest = hashlib.sha256(mesh.read_bytes()).hexdigest()[:16]
    target = cache_folder() / "meshes" / f"{digest}.stl"
    if target.is_file():
        return target
    try:
        import trimesh

        converted = trimesh.load(str(mesh), force="mesh")
        data = converted.export(None, file_type="stl")
    except Exception as error:  # a format or file trimesh cannot read
        reason = " ".join(str(error).split()) or type(error).__name__
        raise MujocoLoadError(
            source, f"MuJoCo cannot read mesh {mesh} and it could not be converted ({reason})"
        ) from None
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=".partial-", suffix=".stl")
    with os.fdopen(handle, "wb") as stream:
        stream.write(data)
    os.replace(temporary, target)
    return target


def prepared_urdf(urdf: Path, source: Path) -> str:
    """The derived URDF ``urdf`` as MuJoCo is to load it (see the module docstring);
    ``source`` is the file errors name (the robot's own URDF)."""
    root = ET.parse(urdf).getroot()
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for mesh in link.iter("mesh"):
            mesh.set("filename", str(_mesh_for_mujoco(source, Path(mesh.get("filename", "")))))
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension, "compiler", strippath="false", fusestatic="false", discardvisual="false",
        balanceinertia="false",
    )  # fmt: skip
    return ET.tostring(root, encoding="unicode")


@dataclass
class MujocoScene:
    """A compiled model and what the world needs to find in it.

    Attributes:
        model: The compiled model.
        qpos, dofs: Index of each arm joint's coordinate and velocity, in the robot's order.
        probe_body: The probe's body.
        body_names: Each body's name (a URDF link's name) by body id.
        pair_bodies: The arm body of each contact pair with the table (pair order).
        pair_inverse_weights: That body's ``body_invweight0`` (translation) [1/kg].
        probe_pairs: The pairs of the probe's geoms.
        table_geom: The table's geom (-1 without a table).
    """

    model: mujoco.MjModel
    qpos: np.ndarray
    dofs: np.ndarray
    probe_body: int
    body_names: list[str]
    pair_bodies: np.ndarray
    pair_inverse_weights: FloatArray
    probe_pairs: np.ndarray
    table_geom: int


def _compile(spec: mujoco.MjSpec, source: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as error:
        raise MujocoLoadError(
            source, f"MuJoCo cannot load this URDF ({' '.join(str(error).split())})"
        ) from None


def build_scene(
    urdf_text: str,
    source: Path,
    *,
    arm_joints: tuple[str, ...],
    tool: str,
    table: Table | None,
    dt: float,
    coulomb: FloatArray,
    payload_mass: float,
    impratio: float,
) -> MujocoScene:
    """Compile the prepared URDF ``urdf_text`` with the table (no contact parameters yet:
    the world sets them) at time step ``dt`` [s], the Coulomb friction ``coulomb`` [N m] on
    the ``arm_joints``, ``payload_mass`` [kg] added to the ``tool`` body."""
    try:
        spec = mujoco.MjSpec.from_string(urdf_text)
    except ValueError as error:
        raise MujocoLoadError(
            source, f"MuJoCo cannot load this URDF ({' '.join(str(error).split())})"
        ) from None
    spec.option.timestep = dt
    spec.option.gravity = [0.0, 0.0, GRAVITY]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = impratio
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    # an unstable step leaves its state for the runner to see (MuJoCo would reset it)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    joints = {joint.name: joint for joint in spec.joints}
    missing = [name for name in arm_joints if name not in joints]
    extra = [name for name in joints if name not in arm_joints]
    if missing or extra:
        problem = f"no joint {missing[0]}" if missing else f"joint {extra[0]} is not an arm joint"
        raise MujocoLoadError(source, f"MuJoCo reads another arm from this URDF ({problem})")
    for name, level in zip(arm_joints, coulomb, strict=True):
        joint = joints[name]
        joint.damping = [0.0, 0.0, 0.0]
        joint.stiffness = [0.0, 0.0, 0.0]
        joint.armature = 0.0
        joint.frictionloss = float(level)
        joint.solimp_friction = [JOINT_FRICTION_IMPEDANCE] * 2 + [0.001, 0.5, 2.0]
        joint.solref_friction = [JOINT_FRICTION_STEPS * dt, 1.0]
    probe = spec.body(tool)
    probe.mass = probe.mass + payload_mass
    arm_geoms = list(spec.geoms)
    for index, geom in enumerate(arm_geoms):
        geom.name = f"uic_geom_{index}"
        geom.contype = geom.conaffinity = 0  # contacts only through the explicit pairs
    arm_geoms = [geom for geom in arm_geoms if _moves(geom.parent)]  # the base cannot press
    if table is not None:
        half = [0.5 * table.size[0], 0.5 * table.size[1], 0.5 * table.thickness]
        spec.worldbody.add_geom(
            name="uic_table", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, contype=0,
            conaffinity=0, pos=[table.center[0], table.center[1], table.height - half[2]],
        )  # fmt: skip
        for index, geom in enumerate(arm_geoms):
            spec.add_pair(
                name=f"uic_pair_{index}", geomname1=geom.name, geomname2="uic_table", condim=3
            )
    model = _compile(spec, source)
    return _scene(model, arm_joints, tool, table is not None)


def _moves(body: mujoco.MjsBody) -> bool:
    """Whether ``body`` or a body it hangs from has a joint (else it is welded to the world)."""
    while body is not None and body.name != "world":
        if body.first_joint() is not None:
            return True
        body = body.parent
    return False


def _scene(
    model: mujoco.MjModel, arm_joints: tuple[str, ...], tool: str, with_table: bool
) -> MujocoScene:
    probe_body = model.body(tool).id
    table_geom = model.geom("uic_table").id if with_table else -1
    arm_geoms = np.where(model.pair_geom1 == table_geom, model.pair_geom2, model.pair_geom1)
    pair_bodies = np.array([model.geom_bodyid[g] for g in arm_geoms], dtype=int)
    return MujocoScene(
        model=model,
        qpos=np.array([model.jnt_qposadr[model.joint(name).id] for name in arm_joints]),
        dofs=np.array([model.jnt_dofadr[model.joint(name).id] for name in arm_joints]),
        probe_body=probe_body,
        body_names=[model.body(index).name for index in range(model.nbody)],
        pair_bodies=pair_bodies,
        pair_inverse_weights=np.array([model.body_invweight0[b, 0] for b in pair_bodies]),
        probe_pairs=np.flatnonzero(pair_bodies == probe_body),
        table_geom=table_geom,
    )


def wrench_at(
    spatial: list[float], point: list[float], center: tuple[float, float, float]
) -> FloatArray:
    """A spatial force of MuJoCo (torque, force about ``point``, world axes) as a wrench
    (force, moment about ``center``) [N, N m], in plain floats (cheaper than numpy here)."""
    mx, my, mz, fx, fy, fz = spatial
    rx, ry, rz = point[0] - center[0], point[1] - center[1], point[2] - center[2]
    return np.array(
        [fx, fy, fz, mx + ry * fz - rz * fy, my + rz * fx - rx * fz, mz + rx * fy - ry * fx]
    )


def _warning(message: str) -> None:
    """MuJoCo's warnings (an unstable simulation, a full contact buffer) go to the package's
    log, not to the standard output and a MUJOCO_LOG.TXT in the working folder: a run that
    diverges is reported by the runner."""
    logging.getLogger("unified_ic").debug("MuJoCo: %s", message)


mujoco.set_mju_user_warning(_warning)
