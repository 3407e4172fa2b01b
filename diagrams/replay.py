"""A run's replay as one self-contained HTML file: Meshcat's own player, no server.

`write_replay(logs, scenario, path)` replays a run's logs without simulating again: a
diagram of the scenario's arm from its URDF (the SCARA of systems/scara_arm.py, or a
UrdfArm's file through systems/planar_arm.py), its links' visual geometry in a
SceneGraph, and a MeshcatVisualizer, no controller. For every frame, 50 per second of
simulated time, the plant's positions are set to the logged q of the sample nearest
the frame's time and the diagram is force-published into the visualizer's recording;
`meshcat.StaticHtml()` of the result is written atomically. The page plays the run at
real time with Meshcat's controls (play, pause, the time slider under "Animation").
`replay_folder(folder)` does that for a run folder (log.npz, scenario.yaml) and writes
`folder/replay.html`.

The scene, in the plane of the arm's motion (the URDF's link boxes are 4 cm thick and
centred on z = 0, and the tool tip is at z = 0; everything below is drawn at the tool
tip's height, read from the plant):

- the arm's links, at `/drake/visualizer/...` (the visualizer's paths);
- CONTOUR_PATH: the contour as a dark grey line, `point_at(s)` sampled every 1 mm over
  the arc length the tip's path covers (`frame(x, y).s` of the logged tip) and a margin
  of 20 % of that span plus 5 cm on each side, or the whole closed contour when that is
  at least its length;
- TRACE_PATH: the tool tip's trace, a green line through every logged (x, y);
- FORCE_PATH: the contact force F_measured as a red arrow from the tip, FORCE_SCALE =
  1 cm per N (10 N is 10 cm). Meshcat animates transforms and properties but not
  geometry, and a RigidTransform cannot stretch a shape, so the arrow is three nodes
  whose tracks the recording holds per frame: the arrow node's transform (origin at the
  tip, +z along F), its "visible" property (hidden below ARROW_MIN_FORCE), and a shaft
  node whose "scale" property [1, 1, L] stretches a unit-length cylinder along its own
  axis (a stretch along the axis leaves the cylinder's normals right, so its lighting
  stays right), plus a cone head placed (and, for arrows shorter than the head, shrunk)
  so that its apex is at tip + FORCE_SCALE·F.

Measured on this machine (pydrake 1.51.1), the 10 s thesis_ch3 run (5001 samples, 501
frames), medians of 3: the file is 2.63 MB (2 628 882 bytes; 2.2 MB of it is Meshcat's
own viewer, three.js and its decoders, which every StaticHtml carries), and writing it
takes 0.075 s once the process's Meshcat exists, 0.11 s for a process's first replay
(which starts Meshcat's server, on a free local port, silently).
tests/test_replay.py opens a replay in headless Chromium and checks that it renders
and that seeking moves the arm.
"""

import logging
import math
import threading
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Cylinder,
    Meshcat,
    MeshcatCone,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.outputs import atomic_write_text
from contour_tracking.diagrams.scenario import Scenario, scenario_from_yaml
from contour_tracking.diagrams.typed_yaml import ScenarioError, read_text
from contour_tracking.systems.planar_arm import UrdfArm, load_arm
from contour_tracking.systems.scara_arm import AddScaraArm

FRAMES_PER_SECOND = 50.0  # frames of the replay per second of simulated time
FORCE_SCALE = 0.01  # m of arrow per N of contact force
LINK_OPACITY = 0.55  # the links let the trace and the arrow under them show through
ARROW_MIN_FORCE = 0.1  # N; a smaller force hides the arrow (1 mm at FORCE_SCALE)

ROOT_PATH = "/drake/replay"  # under /drake, so that Meshcat.Delete() clears it
CONTOUR_PATH = f"{ROOT_PATH}/contour"
TRACE_PATH = f"{ROOT_PATH}/trace"
FORCE_PATH = f"{ROOT_PATH}/force"
VISUALIZER_PREFIX = "visualizer"  # the arm's links are under /drake/visualizer

_CONTOUR_COLOUR = Rgba(0.15, 0.15, 0.15, 1.0)
_TRACE_COLOUR = Rgba(0.1, 0.65, 0.2, 1.0)
_FORCE_COLOUR = Rgba(0.85, 0.1, 0.1, 1.0)
_SHAFT_RADIUS = 0.003  # m
_HEAD_LENGTH = 0.015  # m
_HEAD_RADIUS = 0.008  # m
_CONTOUR_STEP = 0.001  # m between the contour line's samples
_CONTOUR_MAX_POINTS = 5000

_meshcats = threading.local()  # Meshcat must be used from the thread that made it


def _meshcat() -> Meshcat:
    """This thread's Meshcat, made on first use: local only, any free port, no log line."""
    meshcat = getattr(_meshcats, "meshcat", None)
    if meshcat is None:
        drake_logger = logging.getLogger("drake")
        level = drake_logger.level
        drake_logger.setLevel(logging.WARNING)  # "Meshcat listening for connections at ..."
        try:
            meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        finally:
            drake_logger.setLevel(level)
        _meshcats.meshcat = meshcat
    return meshcat


def _frame_samples(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(frames, rows): each replay frame's number and the log row nearest its time."""
    frames = np.arange(0, int(math.floor(t[-1] * FRAMES_PER_SECOND + 1e-9)) + 1)
    if len(t) == 1:
        return frames, np.zeros_like(frames)
    times = frames / FRAMES_PER_SECOND
    after = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    nearer_before = np.abs(t[after - 1] - times) <= np.abs(t[after] - times)
    return frames, np.where(nearer_before, after - 1, after)


def _contour_points(geometry, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """n × 2 points of the contour over the arc length the tip's path covers, and more."""
    s = np.asarray(geometry.frame(x, y).s, dtype=float)
    s = s[np.isfinite(s)]
    low, high = (float(s.min()), float(s.max())) if s.size else (0.0, 0.0)
    margin = 0.2 * (high - low) + 0.05
    low, high = low - margin, high + margin
    if math.isfinite(geometry.length) and high - low >= geometry.length:
        low, high = 0.0, geometry.length  # the whole closed contour
    n = int(min(_CONTOUR_MAX_POINTS, max(2, math.ceil((high - low) / _CONTOUR_STEP) + 1)))
    return np.array([geometry.point_at(si) for si in np.linspace(low, high, n)])


def _line(points_xy: np.ndarray, z: float) -> np.ndarray:
    """3 × n vertices at height z."""
    return np.vstack([points_xy.T, np.full(len(points_xy), z)])


def _add_force_arrow(meshcat: Meshcat) -> None:
    """The arrow's nodes (module docstring): a unit shaft along +z from the arrow's origin,
    and a cone whose apex is at its head node's origin, opening back along −z."""
    meshcat.SetObject(f"{FORCE_PATH}/shaft/cylinder", Cylinder(_SHAFT_RADIUS, 1.0), _FORCE_COLOUR)
    meshcat.SetTransform(f"{FORCE_PATH}/shaft/cylinder", RigidTransform([0.0, 0.0, 0.5]))
    meshcat.SetObject(
        f"{FORCE_PATH}/head/cone",
        MeshcatCone(_HEAD_LENGTH, _HEAD_RADIUS, _HEAD_RADIUS),
        _FORCE_COLOUR,
    )
    meshcat.SetTransform(
        f"{FORCE_PATH}/head/cone", RigidTransform(RotationMatrix.MakeXRotation(np.pi))
    )


def _record_force(animation, frame: int, tip: np.ndarray, force: np.ndarray) -> None:
    """The arrow's tracks at `frame`: F [N] drawn from `tip` (x, y, z) [m]."""
    magnitude = float(np.hypot(force[0], force[1]))
    visible = bool(np.all(np.isfinite(tip)) and magnitude >= ARROW_MIN_FORCE)  # NaN: False
    animation.SetProperty(frame, FORCE_PATH, "visible", visible)
    if not visible:
        return
    length = magnitude * FORCE_SCALE
    # +z of the arrow along F: turn z onto x (about y), then x onto F's direction (about z).
    rotation = RotationMatrix.MakeZRotation(math.atan2(force[1], force[0])) @ (
        RotationMatrix.MakeYRotation(math.pi / 2)
    )
    animation.SetTransform(frame, FORCE_PATH, RigidTransform(rotation, tip))
    head = min(1.0, length / _HEAD_LENGTH)  # shrinks the head of an arrow shorter than it
    shaft = max(length - head * _HEAD_LENGTH, 1e-6)
    animation.SetProperty(frame, f"{FORCE_PATH}/shaft", "scale", [1.0, 1.0, shaft])
    animation.SetTransform(frame, f"{FORCE_PATH}/head", RigidTransform([0.0, 0.0, length]))
    animation.SetProperty(frame, f"{FORCE_PATH}/head", "scale", [head, head, head])


def write_replay(logs: dict, scenario: Scenario, path) -> Path:
    """Writes the replay of a run's `logs` (diagrams/log_schema.py) of `scenario` to
    `path` (HTML, atomically) and returns the path. Needs t, q, x, y and F_measured."""
    t = np.asarray(logs["t"], dtype=float)
    q = np.asarray(logs["q"], dtype=float)
    x, y = np.asarray(logs["x"], dtype=float), np.asarray(logs["y"], dtype=float)
    force = np.asarray(logs["F_measured"], dtype=float)
    if t.size == 0:
        raise ValueError("the logs hold no samples: nothing to replay")

    meshcat = _meshcat()
    meshcat.Delete()  # a previous replay's scene and recording
    meshcat.DeleteRecording()
    meshcat.DeleteAddedControls()  # its visualizer's α slider, which a new one re-adds

    builder = DiagramBuilder()
    if isinstance(scenario.arm, UrdfArm):  # any planar arm: its URDF's visual geometry
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        load_arm(scenario.arm, plant)
    else:
        plant = AddScaraArm(builder, params=scenario.arm, scene_graph=True)
        scene_graph = builder.GetSubsystemByName("scene_graph")
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        scene_graph,
        meshcat,
        MeshcatVisualizerParams(
            publish_period=1.0 / FRAMES_PER_SECOND,
            prefix=VISUALIZER_PREFIX,
            # The visualizer sets each link's opacity to the slider's value (the slider
            # itself is a server control, which the static page does not have).
            enable_alpha_slider=True,
            initial_alpha_slider_value=LINK_OPACITY,
        ),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    tip_z = float(plant.GetFrameByName("tool_tip").CalcPoseInWorld(plant_context).translation()[2])

    # A diverged run's logs may end in non-finite values: the lines leave them out, and
    # the arm keeps its last finite pose.
    tip = np.column_stack([x, y])
    tip = tip[np.all(np.isfinite(tip), axis=1)]
    contour = _contour_points(scenario.wall.geometry(), tip[:, 0], tip[:, 1])
    meshcat.SetLine(CONTOUR_PATH, _line(contour, tip_z), 2.0, _CONTOUR_COLOUR)
    meshcat.SetLine(TRACE_PATH, _line(tip, tip_z), 2.0, _TRACE_COLOUR)
    _add_force_arrow(meshcat)
    _aim_camera(meshcat, np.vstack([contour, tip, [[0.0, 0.0]]]), tip_z)

    animation = visualizer.StartRecording(set_transforms_while_recording=False)
    for frame, row in zip(*_frame_samples(t), strict=True):
        if np.all(np.isfinite(q[row])):
            plant.SetPositions(plant_context, q[row])
        # The recording files a publish at time τ under frame floor(τ·fps); half a frame
        # in keeps floating-point rounding of frame/fps off the frame before.
        context.SetTime((frame + 0.5) / FRAMES_PER_SECOND)
        diagram.ForcedPublish(context)
        _record_force(animation, int(frame), np.array([x[row], y[row], tip_z]), force[row])
    visualizer.PublishRecording()
    return atomic_write_text(Path(path), meshcat.StaticHtml())


def _aim_camera(meshcat: Meshcat, points_xy: np.ndarray, z: float) -> None:
    """Looks down on the scene's points from in front of the arm, steeply."""
    finite = points_xy[np.all(np.isfinite(points_xy), axis=1)]
    low, high = finite.min(axis=0), finite.max(axis=0)
    centre = np.append((low + high) / 2.0, z)
    size = max(float(np.max(high - low)), 0.3)
    meshcat.SetCameraPose(centre + np.array([0.0, -0.35 * size, 1.2 * size]), centre)


def replay_folder(folder) -> Path:
    """Writes `folder/replay.html`, the replay of the run in `folder` (its log.npz and
    scenario.yaml); raises ScenarioError naming a missing file."""
    folder = Path(folder)
    for name in ("log.npz", "scenario.yaml"):
        if not (folder / name).is_file():
            raise ScenarioError(
                f"{folder / name} does not exist: a run folder has log.npz and scenario.yaml"
            )
    scenario_path = folder / "scenario.yaml"
    scenario = scenario_from_yaml(read_text(scenario_path), source=str(scenario_path))
    logs = read_log(folder / "log.npz")
    if not logs["t"].size:
        raise ScenarioError(f"{folder / 'log.npz'}: holds no samples, nothing to replay")
    return write_replay(logs, scenario, folder / "replay.html")
