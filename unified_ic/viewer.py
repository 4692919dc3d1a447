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

from unified_ic.models.robot import RobotModel
from unified_ic.outputs import atomic_file
from unified_ic.replay_log import REPLAY_ARRAYS, ViewerError, check_replay_log
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray, check_positive
from unified_ic.viewer_shapes import (
    arrow_transform,
    place_arrow,
    stiffness_color,
    translation,
)

__all__ = ["MODE_COLORS", "REPLAY_ARRAYS", "ScenarioViewer", "ViewerError", "check_replay_log"]

#: Colour (r, g, b) of the probe's mode marker: impedance, admittance.
MODE_COLORS = ((0.15, 0.35, 1.0), (1.0, 0.55, 0.05))
_ROOT = "unified_ic"
_HIDDEN = (0.0, 0.0, -50.0)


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
        from unified_ic.scenarios.build import scenario_table

        g, root = self._geometry, self.viewer[_ROOT]
        top = scenario_table(self.spec, self.robot)  # in world coordinates
        table = root["table"]
        table.set_object(
            g.Box([top.size[0], top.size[1], top.thickness]),
            g.MeshLambertMaterial(color=stiffness_color(top.stiffness)),
        )
        center_z = top.height - 0.5 * top.thickness
        table.set_transform(translation(top.center[0], top.center[1], center_z))
        for index, patch in enumerate(top.patches):
            node = root["patches"][f"{index}"]
            node.set_object(
                g.Box([patch.size[0], patch.size[1], 0.002]),
                g.MeshLambertMaterial(color=stiffness_color(patch.stiffness)),
            )
            node.set_transform(translation(patch.center[0], patch.center[1], top.height))
        root["x0"].set_object(g.triad(0.08))
        root["force"].set_object(g.Cylinder(1.0, 0.004), g.MeshLambertMaterial(color=0x10B010))
        place_arrow(root["force"], *arrow_transform(np.zeros(3), np.zeros(3)))
        for name, color in zip(("impedance", "admittance"), MODE_COLORS, strict=True):
            rgb = (int(color[0] * 255) << 16) | (int(color[1] * 255) << 8) | int(color[2] * 255)
            root["mode"][name].set_object(
                g.Sphere(0.03), g.MeshLambertMaterial(color=rgb, opacity=0.5, transparent=True)
            )
            root["mode"][name].set_transform(translation(*_HIDDEN))
        self.viewer["/Cameras/default"].set_transform(translation(0.4, 0.0, 0.25))
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [0.85, 0.45, 0.5])

    # -- frames ------------------------------------------------------------------------------
    def _draw(
        self, target: Any, q: FloatArray, x0: FloatArray, force: FloatArray, mode: int
    ) -> None:
        visualizer = self._visualizer
        previous = visualizer.viewer
        visualizer.viewer = target  # pinocchio writes the link transforms into ``target``
        try:
            visualizer.display(self.robot.configuration(q))  # Pinocchio's nq coordinates
        finally:
            visualizer.viewer = previous
        probe = self.robot.frame_pose(np.asarray(q, dtype=float)).translation
        target[_ROOT]["x0"].set_transform(translation(*x0))
        contact = probe - np.array([0.0, 0.0, self._probe])
        force = np.asarray(force, dtype=float)
        if not np.isfinite(force).all():  # a faulty or diverged sample: no arrow
            force = np.zeros(3)
        transform, length = arrow_transform(contact, force)
        place_arrow(target[_ROOT]["force"], transform, length)
        # the marker of the current mode sits on the probe, the other one out of view
        active, hidden = ("admittance", "impedance") if int(mode) else ("impedance", "admittance")
        target[_ROOT]["mode"][active].set_transform(translation(*probe))
        target[_ROOT]["mode"][hidden].set_transform(translation(*_HIDDEN))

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
