"""Meshcat views of arm scenarios: live during a run, animated replays, self-contained HTML.

A thin layer over :class:`pinocchio.visualize.MeshcatVisualizer`, which draws the robot's
meshes from the same derived URDF the simulation loads. On top of it the viewer draws:

- the table and its patches, coloured by stiffness (blue is stiff, red is soft);
- the virtual equilibrium's frame (a triad);
- the measured contact force on the probe, as an arrow;
- the current mode, as a marker around the probe (blue: impedance, orange: admittance).

Meshcat runs a server in a child process (``meshcat-server``); the viewer never opens a
browser and never waits for one. :meth:`ScenarioViewer.save_html` writes a self-contained page
that replays the run from ``file://`` with no server, and :meth:`ScenarioViewer.render_static`
embeds that page in a notebook.

Pacing: the live view (:meth:`ScenarioViewer.observe`) does not slow the run down by default:
it draws at most ``frame_rate`` frames per second of wall time, so it plays as fast as the
simulation runs (the Panda scenarios run several times faster than real time). With
``realtime=True`` it draws one frame per ``1 / frame_rate`` s of simulated time and waits for
the wall clock, so that it plays at the speed of the simulated time. The replay of
:meth:`ScenarioViewer.animate` always plays at the speed of the simulated time.
"""

from __future__ import annotations

import contextlib
import html
import io
import math
import time
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from unified_ic.exceptions import DimensionError, UnifiedICError
from unified_ic.models.robot import RobotModel
from unified_ic.outputs import atomic_file
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray, check_positive

__all__ = ["MODE_COLORS", "REPLAY_ARRAYS", "ScenarioViewer", "ViewerError", "check_replay_log"]

#: Colour (r, g, b) of the probe's mode marker: impedance, admittance.
MODE_COLORS = ((0.15, 0.35, 1.0), (1.0, 0.55, 0.05))
#: Length of the force arrow per newton [m/N].
FORCE_SCALE = 0.01
#: The arrays of a run's log that a replay draws (see :func:`check_replay_log`).
REPLAY_ARRAYS = ("t", "q", "x0", "f_contact", "mode")
_ROOT = "unified_ic"
_HIDDEN = (0.0, 0.0, -50.0)


class ViewerError(UnifiedICError, RuntimeError):
    """Meshcat could not be started or used, or a log cannot be replayed."""


def check_replay_log(log: Mapping[str, np.ndarray], nq: int, *, source: str = "the log") -> int:
    """Check that ``log`` can be replayed on a robot with ``nq`` joint coordinates; returns
    its number of samples. ``source`` names the log in the messages.

    It needs the arrays :data:`REPLAY_ARRAYS`, numeric, with one row per sample: ``t`` [s]
    (strictly increasing), ``q`` (samples, nq) [rad], ``x0`` (samples, 3) [m],
    ``f_contact`` (samples, 3) [N] and ``mode`` (samples,).

    Raises:
        ViewerError: An array is missing or not numeric, there are no samples, or ``t`` does
            not increase.
        DimensionError: An array has the wrong shape.
    """
    missing = [name for name in REPLAY_ARRAYS if name not in log]
    if missing:
        raise ViewerError(
            f"{source} has no array {', '.join(missing)} (a replay needs "
            f"{', '.join(REPLAY_ARRAYS)})"
        )
    arrays = {name: np.asarray(log[name]) for name in REPLAY_ARRAYS}
    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
            raise ViewerError(f"the array {name} of {source} is not numeric ({array.dtype})")
    t = arrays["t"]
    if t.ndim != 1:
        raise DimensionError(f"t of {source}", t.shape, "(samples,)")
    samples = len(t)
    if samples == 0:
        raise ViewerError(f"{source} has no samples to replay")
    expected = {"q": (samples, nq), "x0": (samples, 3), "f_contact": (samples, 3),
                "mode": (samples,)}  # fmt: skip
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise DimensionError(f"{name} of {source}", arrays[name].shape, str(shape))
    if not np.all(np.diff(t) > 0):
        raise ViewerError(f"the time t of {source} is not strictly increasing")
    return samples


def _stiffness_color(stiffness: float) -> int:
    """A colour for a contact stiffness: red (100 N/m) to blue (1e5 N/m), log scale."""
    fraction = min(max((math.log10(max(stiffness, 1e-9)) - 2.0) / 3.0, 0.0), 1.0)
    red, green, blue = 0.85 - 0.6 * fraction, 0.3 + 0.15 * fraction, 0.25 + 0.6 * fraction
    return (int(red * 255) << 16) | (int(green * 255) << 8) | int(blue * 255)


def _arrow_transform(origin: FloatArray, force: FloatArray) -> tuple[FloatArray, float]:
    """The rigid transform of meshcat's unit cylinder (along y, centred) onto the force
    arrow, and the arrow's length (applied as the cylinder's y scale) [m]."""
    length = float(np.linalg.norm(force)) * FORCE_SCALE
    transform = np.eye(4)
    if length < 1e-6:
        transform[:3, 3] = origin
        return transform, 1e-6
    direction = force / np.linalg.norm(force)
    y_axis = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y_axis, direction)
    sine, cosine = float(np.linalg.norm(axis)), float(y_axis @ direction)
    if sine < 1e-9:
        rotation = np.eye(3) if cosine > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / sine
        skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        angle = math.atan2(sine, cosine)
        rotation = np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew
    transform[:3, :3] = rotation
    transform[:3, 3] = origin + 0.5 * length * direction
    return transform, length


def _place_arrow(target: Any, transform: FloatArray, length: float) -> None:
    """Put the unit cylinder onto the arrow. Live, the length goes into the transform matrix
    (the server keeps transforms for clients that connect later, not scale properties); in
    an animation frame, which records only position and rotation, into a scale track."""
    if hasattr(target, "current_frame"):
        target.set_transform(transform)
        target.set_property("scale", "vector3", [1.0, length, 1.0])
    else:
        scaled = transform.copy()
        scaled[:3, :3] = transform[:3, :3] @ np.diag([1.0, length, 1.0])
        target.set_transform(scaled)


class ScenarioViewer:
    """The robot, the table and the controller's state of an arm scenario, in Meshcat.

    Args:
        spec: The scenario (table, patches).
        robot: The robot model (its derived URDF has the meshes).
        zmq_url: Connect to a running ``meshcat-server``; by default a new one is started.
        frame_rate: Live frames per second [1/s] of :meth:`observe`: of wall-clock time by
            default, of simulated time with ``realtime`` (the samples in between are not
            drawn).
        realtime: Make :meth:`observe` wait so that the live view plays at the speed of the
            simulated time (the run then takes at least its duration). By default it never
            waits, and the view plays as fast as the simulation runs.

    Raises:
        ViewerError: Meshcat is not importable or its server cannot be started or reached.

    A viewer is a context manager that closes itself (and its server) on exit.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        robot: RobotModel,
        *,
        zmq_url: str | None = None,
        frame_rate: float = 30.0,
        realtime: bool = False,
    ) -> None:
        try:
            import meshcat
            import meshcat.geometry as geometry
            import pinocchio as pin
            from pinocchio.visualize import MeshcatVisualizer
        except ImportError as error:  # pragma: no cover - dependencies of the package
            raise ViewerError(f"Meshcat is not available ({error}): pip install meshcat") from None
        self.spec = spec
        self.robot = robot
        self.frame_period = 1.0 / check_positive("frame_rate", frame_rate)
        self.realtime = bool(realtime)
        self.reset()
        self._geometry = geometry
        try:
            # meshcat announces its URL on stdout; :meth:`url` gives it to those who show it
            # (the command line prints it once, for a live view only)
            with contextlib.redirect_stdout(io.StringIO()):
                self.viewer = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception as error:  # meshcat raises bare exceptions (zmq, subprocess)
            raise ViewerError(f"could not start or reach the Meshcat server: {error}") from None
        model, collision, visual = pin.buildModelsFromUrdf(str(robot.urdf_path))
        self._visualizer = MeshcatVisualizer(model, collision, visual)
        self._visualizer.initViewer(viewer=self.viewer)
        self._visualizer.loadViewerModel(rootNodeName=f"{_ROOT}/robot")
        self._draw_world()
        self._probe = robot.settings.tool.radius

    # -- the static scene ------------------------------------------------------------------
    def _draw_world(self) -> None:
        g, spec, root = self._geometry, self.spec, self.viewer[_ROOT]
        table = root["table"]
        table.set_object(
            g.Box([spec.table_size[0], spec.table_size[1], spec.table_thickness]),
            g.MeshLambertMaterial(color=_stiffness_color(spec.table_stiffness)),
        )
        center_z = spec.table_height - 0.5 * spec.table_thickness
        table.set_transform(_translation(spec.table_center[0], spec.table_center[1], center_z))
        for index, patch in enumerate(spec.patches):
            node = root["patches"][f"{index}"]
            node.set_object(
                g.Box([patch.size[0], patch.size[1], 0.002]),
                g.MeshLambertMaterial(color=_stiffness_color(patch.stiffness)),
            )
            node.set_transform(_translation(patch.center[0], patch.center[1], spec.table_height))
        root["x0"].set_object(g.triad(0.08))
        root["force"].set_object(g.Cylinder(1.0, 0.004), g.MeshLambertMaterial(color=0x10B010))
        _place_arrow(root["force"], *_arrow_transform(np.zeros(3), np.zeros(3)))
        for name, color in zip(("impedance", "admittance"), MODE_COLORS, strict=True):
            rgb = (int(color[0] * 255) << 16) | (int(color[1] * 255) << 8) | int(color[2] * 255)
            root["mode"][name].set_object(
                g.Sphere(0.03), g.MeshLambertMaterial(color=rgb, opacity=0.5, transparent=True)
            )
            root["mode"][name].set_transform(_translation(*_HIDDEN))
        self.viewer["/Cameras/default"].set_transform(_translation(0.4, 0.0, 0.25))
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [0.85, 0.45, 0.5])

    # -- frames ------------------------------------------------------------------------------
    def _draw(
        self, target: Any, q: FloatArray, x0: FloatArray, force: FloatArray, mode: int
    ) -> None:
        visualizer = self._visualizer
        previous = visualizer.viewer
        visualizer.viewer = target  # pinocchio writes the link transforms into ``target``
        try:
            visualizer.display(np.asarray(q, dtype=float))
        finally:
            visualizer.viewer = previous
        probe = self.robot.frame_pose(np.asarray(q, dtype=float)).translation
        target[_ROOT]["x0"].set_transform(_translation(*x0))
        contact = probe - np.array([0.0, 0.0, self._probe])
        transform, length = _arrow_transform(contact, np.asarray(force))
        _place_arrow(target[_ROOT]["force"], transform, length)
        # the marker of the current mode sits on the probe, the other one out of view
        active, hidden = ("admittance", "impedance") if int(mode) else ("impedance", "admittance")
        target[_ROOT]["mode"][active].set_transform(_translation(*probe))
        target[_ROOT]["mode"][hidden].set_transform(_translation(*_HIDDEN))

    def show(self, q: FloatArray, x0: FloatArray, force: FloatArray, mode: int) -> None:
        """Draw one state now: posture ``q`` [rad], virtual equilibrium position ``x0`` [m],
        measured contact force ``force`` (world) [N], ``mode`` (0 impedance, 1 admittance)."""
        self._draw(self.viewer, q, x0, force, mode)

    def reset(self) -> None:
        """Restart the clock of :meth:`observe` (before a new run)."""
        self._samples = 0  # calls of observe: the simulated time is _samples * spec.dt
        self._clock_start = -math.inf  # wall time [s] of the first call (with realtime)
        self._last_frame = -1  # index of the last frame drawn (with realtime)
        self._last_update = -math.inf  # wall time [s] of the last frame drawn (without)

    def observe(self, q: FloatArray, x0: FloatArray, force: FloatArray, mode: int) -> None:
        """The live view of a run: called at every sample (of ``spec.dt``), it draws like
        :meth:`show` at most ``frame_rate`` times per second.

        By default of wall time, and it never waits: the view plays as fast as the run.
        With ``realtime``, one frame per ``1 / frame_rate`` s of simulated time, each drawn
        once the wall clock (started by the first call) has reached its simulated time.
        """
        if not self.realtime:
            now = time.monotonic()
            if now - self._last_update >= self.frame_period:
                self._last_update = now
                self.show(q, x0, force, mode)
            return
        simulated = self._samples * self.spec.dt
        self._samples += 1
        if self._samples == 1:
            self._clock_start = time.monotonic()
        frame = math.floor(simulated / self.frame_period + 1e-9)
        if frame > self._last_frame:
            self._last_frame = frame
            ahead = self._clock_start + simulated - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
            self.show(q, x0, force, mode)

    def animate(self, log: Mapping[str, np.ndarray], frame_rate: float = 30.0) -> int:
        """Load ``log`` (a scenario run's arrays, see :func:`check_replay_log`) as a looping
        animation; returns its number of frames.

        It draws every ``stride``-th sample, with ``stride`` the whole number of samples
        nearest to ``1 / frame_rate`` s, and plays at the speed of the simulated time: at
        animation time ``T`` [s] it shows the log at ``t = t[0] + T``. The scene itself (what
        a page shows before the animation starts) is set to the log's first sample.

        Raises:
            ViewerError, DimensionError: ``log`` cannot be replayed.
        """
        from meshcat.animation import Animation

        check_positive("frame_rate", frame_rate)
        count = check_replay_log(log, self.robot.nq)
        t = np.asarray(log["t"], dtype=float)
        dt = float(t[1] - t[0]) if count > 1 else 1.0 / frame_rate
        stride = max(1, round(1.0 / (frame_rate * dt)))
        animation = Animation(default_framerate=1.0 / (stride * dt))
        samples = range(0, count, stride)
        for frame_index, k in enumerate(samples):
            with animation.at_frame(self.viewer, frame_index) as frame:
                self._draw(
                    frame, log["q"][k], log["x0"][k], log["f_contact"][k], int(log["mode"][k])
                )
        # The scene's own transforms become the first frame's. A page applies them after the
        # animation has started, and three.js writes an animated value only when it changes:
        # a node whose track is constant would otherwise keep a transform of another moment.
        self.show(log["q"][0], log["x0"][0], log["f_contact"][0], int(log["mode"][0]))
        self.viewer.set_animation(animation, play=True, repetitions=10_000)
        return len(samples)

    # -- output ------------------------------------------------------------------------------
    def url(self) -> str:
        """The address of the live page."""
        return str(self.viewer.url())

    def static_html(self) -> str:
        """The scene (and animation, if any) as one self-contained HTML page."""
        return str(self.viewer.static_html())

    def render_static(self, height: int = 450) -> Any:
        """The :meth:`static_html` page in an iframe (``srcdoc``), for a notebook cell: an
        ``IPython.display.HTML`` that keeps working after :meth:`close` (a snapshot: later
        changes do not show). ``height`` in [px]."""
        from IPython.display import HTML

        page = html.escape(self.static_html(), quote=True)
        return HTML(
            f'<div style="height: {int(height)}px; width: 100%; resize: vertical; '
            f'overflow: hidden"><iframe srcdoc="{page}" style="width: 100%; height: 100%; '
            'border: none"></iframe></div>'
        )

    def save_html(self, path: Path) -> None:
        """Write :meth:`static_html` to ``path`` atomically."""
        with atomic_file(Path(path)) as temporary:
            temporary.write_text(self.static_html())

    def close(self) -> None:
        """Close the connection and stop the Meshcat server this viewer started (if any)."""
        window = getattr(self.viewer, "window", None)
        socket = getattr(window, "zmq_socket", None)
        if socket is not None and not socket.closed:
            socket.close(linger=0)
        server = getattr(window, "server_proc", None)
        if server is not None:
            if server.poll() is None:
                server.kill()
                server.wait(timeout=5)
            for stream in (server.stdin, server.stdout, server.stderr):
                if stream is not None:
                    stream.close()

    def __enter__(self) -> ScenarioViewer:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def _translation(x: float, y: float, z: float) -> FloatArray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform
