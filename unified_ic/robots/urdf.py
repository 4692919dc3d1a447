"""Find a robot's URDF among installed files and derive the one both simulators load.

The derived URDF (written to a cache folder, never into the repository) differs from the
original in four ways: mesh URIs ``package://...`` become absolute paths (PyBullet cannot
resolve package URIs), the locked joints become fixed joints at their locked position, a
link without ``<inertial>`` gets an explicit zero one (Pinocchio gives such a link no
inertia, PyBullet 1 kg and 1 kg m^2: the two models would differ), and the tool (a spherical
probe link) is added on its mount. Pinocchio and PyBullet load the
same derived file, so their models agree by construction. The original is checked first
(:mod:`unified_ic.robots.urdf_checks`): a bad value is named in one line before urdfdom
reads it.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.metadata
import logging
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from unified_ic.data import cache_folder
from unified_ic.exceptions import UnknownNameError
from unified_ic.robots.settings import RobotSettings, SettingsFileError
from unified_ic.robots.urdf_checks import (
    check_locked_position,
    check_urdf_tree,
    check_urdf_values,
)

__all__ = ["derived_urdf", "links_without_inertia", "package_share", "source_urdf"]

_FORMAT_VERSION = "3"  # 3: the values are checked when derived


def package_share(package: str) -> Path:
    """The ``share`` folder of an installed cmeel distribution (holds ``share/<package>``).

    Found through the distribution's file list (importlib.metadata), not a fixed path.
    """
    try:
        files = importlib.metadata.files(package) or []
    except importlib.metadata.PackageNotFoundError:
        raise SettingsFileError(package, "this distribution is not installed") from None
    marker = f"/share/{package}/"
    for entry in files:
        text = "/" + str(entry).replace(os.sep, "/")
        if marker in text:
            located = Path(str(entry.locate()))
            depth = text[text.index(marker) + len(marker) :].count("/") + 1
            return located.parents[depth]
    raise SettingsFileError(package, f"no share/{package}/ folder among its files")


def source_urdf(settings: RobotSettings) -> Path:
    """The original URDF file named by the settings."""
    if not settings.urdf_package:  # a URDF by path
        path = Path(settings.urdf_file)
        if not path.is_file():
            raise SettingsFileError(settings.source or settings.name, f"URDF not found: {path}")
        return path
    path = _installed_file(settings.urdf_package, settings.urdf_file)
    if not path.is_file():
        raise SettingsFileError(settings.source or settings.name, f"URDF not found: {path}")
    return path


def _installed_file(package: str, file: str) -> Path:
    """``share/<package>/<file>`` of a cmeel distribution (example-robot-data), or ``file``
    among the distribution's own files (one that ships its URDF inside its module, as
    franky-sim does)."""
    try:
        return package_share(package) / package / file
    except SettingsFileError as error:
        if "no share/" not in error.problem:  # not installed
            raise
    for entry in importlib.metadata.files(package) or []:
        if str(entry).replace(os.sep, "/") == file:
            return Path(str(entry.locate()))
    raise SettingsFileError(package, f"neither share/{package}/ nor {file} among its files")


def _rotation(rpy: str | None) -> np.ndarray:
    if not rpy:
        return np.eye(3)
    roll, pitch, yaw = (float(v) for v in rpy.split())
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def _vector(text: str | None, default: float = 0.0) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.full(3, default)


def _moving_links_without_inertial(root: ET.Element) -> list[ET.Element]:
    """The links that are a joint's child (not the fixed root) and have no ``<inertial>``."""
    children = {child.get("link") for joint in root.iter("joint") for child in joint.iter("child")}
    return [
        link for link in root.findall("link")
        if link.get("name") in children and link.find("inertial") is None
    ]  # fmt: skip


def links_without_inertia(settings: RobotSettings) -> list[str]:
    """The links of the robot's URDF that have no ``<inertial>`` (zero inertia in both
    models: see the module docstring), the root link aside."""
    root = ET.parse(source_urdf(settings)).getroot()
    return [str(link.get("name")) for link in _moving_links_without_inertial(root)]


def _mesh_path(settings: RobotSettings, source: Path, filename: str) -> Path:
    """The absolute path of a mesh URI: ``package://NAME/...`` in the installed distribution's
    share folder, or (a URDF by path) in the folder ``NAME`` found beside the URDF or above
    it, as ROS lays packages out; ``file://`` and plain paths relative to the URDF's folder."""
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        if settings.urdf_package:
            return package_share(settings.urdf_package) / rest
        name, _, inside = rest.partition("/")
        for folder in source.resolve().parents:
            if folder.name == name:
                return folder / inside
            if (folder / name).is_dir():
                return folder / name / inside
        raise SettingsFileError(
            source, f"mesh {filename}: no folder {name!r} beside or above the URDF"
        )
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    return source.parent / filename  # an absolute path stays as it is


def _derive(settings: RobotSettings, source: Path) -> str:
    try:
        tree = ET.parse(source)
    except ET.ParseError as error:
        raise SettingsFileError(source, f"is not valid URDF XML ({error})") from None
    root = tree.getroot()
    check_urdf_tree(root, source)  # before urdfdom prints its own errors on them
    check_urdf_values(root, source, [name for name, _ in settings.locked_joints])
    for link in _moving_links_without_inertial(root):
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value="0")
        ET.SubElement(inertial, "inertia", ixx="0", iyy="0", izz="0", ixy="0", ixz="0", iyz="0")
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        path = _mesh_path(settings, source, filename)
        if not path.is_file():
            raise SettingsFileError(source, f"mesh {filename} not found (looked at {path})")
        mesh.set("filename", str(path))
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    links = {link.get("name") for link in root.findall("link")}
    for name, position in settings.locked_joints:
        joint = joints.get(name)
        if joint is None:
            raise UnknownNameError("joint to lock", name, [n for n in joints if n])
        check_locked_position(joint, name, position, Path(settings.source).name or settings.name)
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
        axis_element = joint.find("axis")
        axis = _vector(axis_element.get("xyz") if axis_element is not None else None, 0.0)
        if axis_element is None:
            axis = np.array([1.0, 0.0, 0.0])  # the URDF default axis
        if joint.get("type") == "prismatic":
            offset = _rotation(origin.get("rpy")) @ (axis * position)
            origin.set("xyz", " ".join(f"{v:.12g}" for v in _vector(origin.get("xyz")) + offset))
        elif joint.get("type") in ("revolute", "continuous") and position != 0.0:
            rotation = _rotation(origin.get("rpy")) @ pin.exp3(axis * position)
            origin.set("rpy", " ".join(f"{v:.12g}" for v in pin.rpy.matrixToRpy(rotation)))
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
            for element in joint.findall(tag):
                joint.remove(element)
    for name in settings.arm_joints:
        if name not in joints:
            raise UnknownNameError("arm joint", name, [n for n in joints if n])
    tool = settings.tool
    if tool.parent not in links:
        raise UnknownNameError("tool parent link", tool.parent, [n for n in links if n])
    if tool.name in links or f"{tool.name}_joint" in joints:
        raise SettingsFileError(
            settings.source, f"tool name {tool.name!r} is already a link (or {tool.name}_joint a "
            "joint): the tool adds that link and its mount joint",
        )  # fmt: skip
    inertia = 0.4 * tool.mass * tool.radius**2
    link = ET.SubElement(root, "link", name=tool.name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{tool.mass:.12g}")
    ET.SubElement(
        inertial, "inertia", ixx=f"{inertia:.12g}", iyy=f"{inertia:.12g}", izz=f"{inertia:.12g}",
        ixy="0", ixz="0", iyz="0",
    )  # fmt: skip
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag)
        ET.SubElement(element, "origin", xyz="0 0 0", rpy="0 0 0")
        geometry = ET.SubElement(element, "geometry")
        ET.SubElement(geometry, "sphere", radius=f"{tool.radius:.12g}")
    mount = ET.SubElement(root, "joint", name=f"{tool.name}_joint", type="fixed")
    ET.SubElement(mount, "parent", link=tool.parent)
    ET.SubElement(mount, "child", link=tool.name)
    ET.SubElement(mount, "origin", xyz=" ".join(f"{v:.12g}" for v in tool.position), rpy="0 0 0")
    return ET.tostring(root, encoding="unicode")


def derived_urdf(settings: RobotSettings) -> Path:
    """Path of the derived URDF in the cache folder, written on first use.

    The file name carries a hash of the source URDF and the settings, so a change of either
    makes a new file; the write is atomic (concurrent processes are safe).
    """
    source = source_urdf(settings)
    key = hashlib.sha256()
    key.update(_FORMAT_VERSION.encode())
    key.update(source.read_bytes())
    key.update(repr(settings).encode())
    name = f"{_readable(settings.name)}-{key.hexdigest()[:16]}.urdf"
    target = cache_folder() / "urdf" / name
    if target.is_file():
        return target
    text = _derive(settings, source)
    try:
        return _write_atomically(target, text)
    except OSError as error:  # the cache cannot be written: this process's own folder
        if not _FALLBACK:
            _FALLBACK.append(Path(tempfile.mkdtemp(prefix="unified_ic-urdf-")))
            atexit.register(shutil.rmtree, _FALLBACK[0], ignore_errors=True)
            logging.getLogger("unified_ic").warning(
                "warning: cannot write the cache folder %s (%s; set UNIFIED_IC_CACHE to a "
                "writable folder): derived URDFs go to %s for this process", target.parent,
                error.strerror or error, _FALLBACK[0],
            )  # fmt: skip
        fallback = _FALLBACK[0] / name
        return fallback if fallback.is_file() else _write_atomically(fallback, text)


def _readable(name: str) -> str:
    """The readable part of a derived URDF's file name: ``name`` (the robot file's, which
    must not choose a path) cut to letters, digits, ``_`` and ``-`` (the hash makes the file
    name unique)."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name)[:40].strip("_") or "robot"


_FALLBACK: list[Path] = []  # this process's folder for derived URDFs, if the cache fails


def _write_atomically(target: Path, text: str) -> Path:
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=".partial-", suffix=".urdf")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    os.replace(temporary, target)
    return target
