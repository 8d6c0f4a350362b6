"""`amphibot video` and `amphibot snapshots`: a gait as an MP4 clip, or as a snapshot strip like seed fig. 7.

Both run the gait through the in-process lab (:class:`amphibot.inprocess.InProcessLab`:
the head MCU's fixed-point CPG, the PD servos, the world), record the model's qpos
at the sample times, and render them headless with ``mujoco.Renderer`` (OSMesa where
``MUJOCO_GL=osmesa``) on the model *with* its visual geoms (the lab runs the model
without them; the trajectory is the same to the bit, see ``sim_bridge.robot.build_mjcf``).

Cameras (MuJoCo free cameras, framed from the recorded trajectory):

- ``top``: straight down, +x to the right and +y up as the lab's overhead camera,
  fixed, framing every element centre of the whole clip;
- ``side``: from the robot's right (-y), 20 deg above the surface, fixed, framing the
  clip's extent along x;
- ``follow``: 2.4 m away, 35 deg above the surface, ahead of the robot on its right,
  looking at the mean of the element centres of each frame.

All with a 25 deg vertical field of view (a long lens: little perspective).

Snapshots: the body every ``every_s`` (seed figs. 7, 9, 12: 0.12 s) over one image, as a
photograph with several exposures: each snapshot is rendered from one fixed camera,
the robot's pixels are those that differ from a render of the same view without
the robot, and they are laid over that background from the oldest to the newest,
the older ones more transparent (the newest opaque), each exposure shaded as rendered
but in a colour of its own (yellow, the oldest, to purple, the newest), so bodies that
overlap (the robot advances less than an element between snapshots) stay apart.

Video: encoded with the ffmpeg that ``imageio-ffmpeg`` bundles (libx264, yuv420p),
one frame per ``1/fps`` s of sim time (the nearest 10 ms control tick).
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from amphibot.inprocess import InProcessLab
from lab_core.gait import GaitParams
from lab_core.robot import BODY_LENGTH_M, CONTROL_PERIOD_S
from sim_bridge.presets import load_preset
from sim_bridge.robot import RobotSpec
from sim_bridge.sim import Simulation

CAMERAS = ("top", "side", "follow")
SNAPSHOT_CAMERAS = ("top", "side")
SNAPSHOT_EVERY_S = 0.12
"""Time between the seed's snapshots (figs. 7, 9, 12) [s]."""
VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov")
"""Containers the bundled ffmpeg writes H.264 into, chosen by the output's suffix."""
SNAPSHOT_SUFFIXES = (".png",)
SECONDS_MAX_S = 3600.0
"""Longest clip and longest settle before the first frame [s of sim time]."""
SNAPSHOT_SPAN_MAX_S = 600.0
"""Longest span of a snapshot strip [s of sim time]."""
FPS_RANGE = (1.0, 120.0)
"""Frames per second of sim time a clip may have."""
EVERY_RANGE_S = (0.01, 60.0)
"""Time between snapshots [s]: from one control tick up to a minute."""
IMAGE_RANGE_PX = (16, 4096)
"""Width and height of an image [px] (even: yuv420p halves both); 4096: a reasonable offscreen buffer."""
OLDEST_ALPHA = 0.5
"""Opacity of the oldest snapshot; it rises linearly to 1 for the newest."""

_ROBOT_GROUP = 2  # the robot's geoms are drawn in this geom group, so one render can leave them out
_FRAME_PAD_M = 0.12  # around the element centres: half an element plus a margin
_MASK_THRESHOLD = 6  # grey levels: a pixel the robot changes (renders are deterministic)
_FOVY_DEG = 25.0  # a long lens from further away: less perspective, the casings seen nearly from above
_FOLLOW = (2.4, 125.0, -35.0)  # follow camera: distance [m], azimuth [deg], elevation [deg]


@dataclass(frozen=True)
class Recording:
    """A gait's trajectory at sample times: ``times_s`` [s of sim time], ``qpos`` (n, nq) of ``mjcf``'s model."""

    mjcf: str
    times_s: NDArray[np.float64]
    qpos: NDArray[np.float64]


def output_problem(path: Path, suffixes: Sequence[str]) -> str | None:
    """Why ``path`` cannot take an output file with one of ``suffixes``, or None.

    Its folder must already exist (nothing is created on the way), and ``path`` be a file that
    can be written: a new one, or an existing regular file, which is then replaced (as
    ``ffmpeg -y`` does). The check opens it as the writer will (a new file is removed again; an
    existing one is opened to append nothing), so a read-only disk or a root-owned folder is
    found before the simulation, not after it.
    """
    if path.is_dir():
        return "is a folder, expected a file name"
    if path.suffix.lower() not in suffixes:
        return f"expected a {'/'.join(suffixes)} file"
    if path.exists() and not path.is_file():
        return "exists and is not a regular file"
    folder = path.parent
    if not folder.exists():
        return f"no folder {folder} (create it first)"
    if not folder.is_dir():
        return f"{folder} is not a folder"
    try:
        if path.exists():
            with open(path, "ab"):
                pass
        else:
            with open(path, "xb"):
                pass
            os.unlink(path)
    except OSError as exc:
        return f"cannot be written ({exc.strerror})"
    return None


def _check_output(path: Path, suffixes: Sequence[str]) -> None:
    if (problem := output_problem(path, suffixes)) is not None:
        raise ValueError(f"output {str(path)!r}: {problem}")


def _check_size(width: int, height: int) -> None:
    lo, hi = IMAGE_RANGE_PX
    if not all(isinstance(v, int) and lo <= v <= hi and v % 2 == 0 for v in (width, height)):
        raise ValueError(f"image size {width} x {height}: both must be even, {lo}..{hi} pixels")


def gait_of(amplitude_rad: float, phase_lag_cycles: float, amplitude_gain: float, frequency_hz: float) -> GaitParams:
    """The straight gait (A, Φ, α₁) at ``frequency_hz``; raises ValueError naming the field out of range."""
    return GaitParams.straight(frequency_hz, amplitude_rad, phase_lag_cycles, amplitude_gain)


def record(world: str, gait: GaitParams, times_s: Sequence[float], progress: Progress | None = None,
           spec: RobotSpec | None = None) -> Recording:
    """Run ``gait`` from the world's start pose and keep qpos at each of ``times_s`` (nearest control tick);
    ``spec``: the robot's physical parameters (a preset's; None: the ``sim`` preset's)."""
    ticks = [round(t / CONTROL_PERIOD_S) for t in times_s]
    if any(k < 0 for k in ticks) or ticks != sorted(ticks):
        raise ValueError(f"sample times must be >= 0 s and increasing, got {list(times_s)[:5]}...")
    lab = InProcessLab(world, gait, spec=spec)
    task = progress.add_task("simulating", total=ticks[-1] if ticks else 0) if progress else None
    rows = []
    for k in ticks:
        while lab.tick < k:
            lab.step()
        rows.append(lab.sim.data.qpos.copy())
        if progress is not None:
            progress.update(task, completed=k)
    mjcf = Simulation(world, spec or RobotSpec()).mjcf  # the same model with the geoms a renderer needs
    return Recording(mjcf, np.asarray([k * CONTROL_PERIOD_S for k in ticks]), np.asarray(rows))


class Stage:
    """A renderer of a model posed from qpos (``width`` x ``height`` pixels); ``close()`` frees the GL context."""

    def __init__(self, mjcf: str, width: int, height: int) -> None:
        _check_size(width, height)
        self.model = mujoco.MjModel.from_xml_string(mjcf)
        m = self.model
        # An offscreen buffer of exactly the image: OSMesa reads back the whole buffer's worth of work.
        m.vis.global_.offwidth, m.vis.global_.offheight = width, height
        m.vis.global_.fovy = _FOVY_DEG
        m.geom_group[m.geom_bodyid != 0] = _ROBOT_GROUP
        self.data = mujoco.MjData(m)
        self.width, self.height = width, height
        self.renderer = mujoco.Renderer(m, height, width)
        self._body_ids = np.arange(1, m.nbody)
        self._hidden = mujoco.MjvOption()
        self._hidden.geomgroup[_ROBOT_GROUP] = 0

    def pose(self, qpos: NDArray[np.float64]) -> None:
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)

    def centres(self) -> NDArray[np.float64]:
        """The robot's body positions in the current pose, (n, 3) [m]."""
        return self.data.xpos[self._body_ids].copy()

    def render(self, camera: mujoco.MjvCamera, robot: bool = True) -> NDArray[np.uint8]:
        """RGB image (height, width, 3) of the current pose; ``robot=False`` leaves the robot out."""
        if robot:
            self.renderer.update_scene(self.data, camera)
        else:
            self.renderer.update_scene(self.data, camera, scene_option=self._hidden)
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def _camera(lookat, distance: float, azimuth_deg: float, elevation_deg: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth_deg, elevation_deg
    return cam


def framing(kind: str, centres: NDArray[np.float64], aspect: float, fovy_deg: float) -> mujoco.MjvCamera:
    """A fixed camera (``top`` or ``side``) that sees every point of ``centres`` (n, 3) [m] at image aspect w/h."""
    lo, hi = centres[:, :2].min(axis=0) - _FRAME_PAD_M, centres[:, :2].max(axis=0) + _FRAME_PAD_M
    mid = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, float(centres[:, 2].mean())])  # the robot's plane
    half_x, half_y = (hi - lo) / 2
    tan_v = math.tan(math.radians(fovy_deg) / 2)
    tan_h = tan_v * aspect
    if kind == "top":
        return _camera(mid, 1.05 * max(half_x / tan_h, half_y / tan_v), 90.0, -90.0)
    if kind == "side":
        return _camera(mid, 1.1 * max(half_x / tan_h, (half_y + 0.3) / tan_v, 0.6), 90.0, -20.0)
    raise ValueError(f"camera = {kind!r}, allowed: {', '.join(SNAPSHOT_CAMERAS)} (fixed cameras)")


def _progress(console: Console | None) -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=console or Console(stderr=True), transient=False)


def _trajectory_centres(stage: Stage, qpos: NDArray[np.float64]) -> NDArray[np.float64]:
    points = []
    for q in qpos:
        stage.pose(q)
        points.append(stage.centres())
    return np.concatenate(points)


def write_video(path: Path, world: str, gait: GaitParams, *, seconds: float = 10.0, fps: float = 30.0,
                settle_s: float = 0.0, camera: str = "follow", width: int = 640, height: int = 480,
                console: Console | None = None, spec: RobotSpec | None = None) -> int:
    """Render ``seconds`` of ``gait`` in ``world`` (after ``settle_s``) to an MP4 at ``path``; returns the frame count."""
    if camera not in CAMERAS:
        raise ValueError(f"camera = {camera!r}, allowed: {', '.join(CAMERAS)}")
    if not (0.0 < seconds <= SECONDS_MAX_S and FPS_RANGE[0] <= fps <= FPS_RANGE[1]
            and 0.0 <= settle_s <= SECONDS_MAX_S):
        raise ValueError(f"seconds = {seconds!r} (above 0 up to {SECONDS_MAX_S:g} s), fps = {fps!r} "
                         f"({FPS_RANGE[0]:g}..{FPS_RANGE[1]:g}), settle = {settle_s!r} (0..{SECONDS_MAX_S:g} s)")
    _check_size(width, height)
    n = max(1, round(seconds * fps))
    path.parent.mkdir(parents=True, exist_ok=True)  # a run folder's own subfolders; the CLI checked -o's folder
    _check_output(path, VIDEO_SUFFIXES)
    with _progress(console) as progress:
        rec = record(world, gait, [settle_s + i / fps for i in range(n)], progress, spec)
        render_video(path, rec, fps=fps, camera=camera, width=width, height=height, progress=progress)
    return n


def render_video(path: Path, rec: Recording, *, fps: float, camera: str, width: int, height: int,
                 progress: Progress) -> None:
    """Render a recording (any robot's model and its qpos) to an H.264 file at ``path``, one frame per pose."""
    import imageio_ffmpeg

    stage = Stage(rec.mjcf, width, height)
    try:
        fovy = float(stage.model.vis.global_.fovy)
        fixed = None if camera == "follow" else framing(camera, _trajectory_centres(stage, rec.qpos),
                                                       width / height, fovy)
        writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=2, quality=7)
        writer.send(None)
        task = progress.add_task(f"rendering {path.name}", total=len(rec.qpos))
        try:
            for q in rec.qpos:
                stage.pose(q)
                cam = fixed if fixed is not None else _camera(stage.centres().mean(axis=0), *_FOLLOW)
                writer.send(np.ascontiguousarray(stage.render(cam)))
                progress.advance(task)
        finally:
            writer.close()
    finally:
        stage.close()


def composite(background: NDArray[np.uint8], frames: Sequence[NDArray[np.uint8]],
              oldest_alpha: float = OLDEST_ALPHA) -> NDArray[np.uint8]:
    """Lay the pixels in which each frame differs from ``background`` over it, oldest first.

    Each exposure keeps its shading but takes a colour of its own (matplotlib's viridis, from
    yellow for the oldest to purple for the newest), and its opacity rises from ``oldest_alpha``
    to 1, so overlapping bodies stay apart.
    """
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    out = background.astype(np.float64)
    base = background.astype(np.int16)
    n = len(frames)
    for i, frame in enumerate(frames):
        age = 0.0 if n == 1 else 1.0 - i / (n - 1)  # 1 for the oldest, 0 for the newest
        alpha = 1.0 - (1.0 - oldest_alpha) * age
        mask = np.abs(frame.astype(np.int16) - base).max(axis=2) > _MASK_THRESHOLD
        if not mask.any():
            continue
        luminance = frame[mask].astype(np.float64).mean(axis=1, keepdims=True)
        shade = np.clip(luminance / max(1.0, float(np.percentile(luminance, 90))), 0.0, 1.4)
        tint = 255.0 * np.asarray(cmap(0.1 + 0.8 * age)[:3])
        out[mask] = (1.0 - alpha) * out[mask] + alpha * np.clip(shade * tint, 0.0, 255.0)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


READABLE_TRAVEL_BODY_LENGTHS = 4.0
"""A default strip whose body travels further than this many body lengths (a slide down a slope at tens
of m/s) is taken at shorter steps, so that it spans about this much: the robot stays readable."""
KEY_BAND_PX = 70
"""Height [px] of the band under a snapshot strip's image that holds the time key."""


def image_projection(cam: mujoco.MjvCamera, width: int, height: int, fovy_deg: float):
    """World points (n, 3) [m] -> pixel coordinates (n, 2) (x right, y down) of a free camera's image."""
    az, el = math.radians(cam.azimuth), math.radians(cam.elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(forward, up)
    eye = np.asarray(cam.lookat, float) - cam.distance * forward
    focal = (height / 2) / math.tan(math.radians(fovy_deg) / 2)

    def project(points) -> NDArray[np.float64]:
        v = np.atleast_2d(np.asarray(points, float)) - eye
        depth = v @ forward
        return np.column_stack([width / 2 + focal * (v @ right) / depth, height / 2 - focal * (v @ up) / depth])

    return project


def scale_bar_m(metres_per_px: float, width_px: int) -> float:
    """A round length [m] (1, 2 or 5 times a power of ten) about a fifth of the image's width."""
    target = 0.2 * width_px * metres_per_px
    exponent = math.floor(math.log10(target))
    return max((m * 10.0 ** exponent for m in (1, 2, 5)), key=lambda v: (v <= target, v))


def annotate_strip(image: NDArray[np.uint8], times_s: Sequence[float], metres_per_px: float,
                   travel_px: tuple[tuple[float, float], tuple[float, float]] | None, title: str = ""):
    """The strip as a matplotlib figure of the image's size plus a key band: a scale bar (at the robot's
    distance), an arrow from the first to the last position (the direction of travel) and the time key
    (the snapshots' colours, oldest yellow to newest purple, over their sim times [s])."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap, Normalize

    height, width = image.shape[:2]
    total = height + KEY_BAND_PX
    fig = plt.figure(figsize=(width / 100, total / 100), dpi=100)
    ax = fig.add_axes((0.0, KEY_BAND_PX / total, 1.0, height / total))
    ax.imshow(image, interpolation="nearest")
    ax.set_axis_off()
    bar_m = scale_bar_m(metres_per_px, width)
    bar_px = bar_m / metres_per_px
    x0, y0 = 0.04 * width, 0.92 * height
    ax.plot([x0, x0 + bar_px], [y0, y0], color="w", lw=3, solid_capstyle="butt", gid="scale_bar")
    ax.text(x0 + bar_px / 2, y0 - 0.03 * height, f"{bar_m:g} m", color="w", ha="center", va="bottom", fontsize=9)
    if travel_px is not None:
        (ax_, ay), (bx, by) = travel_px
        ax.annotate("", xy=(bx, by), xytext=(ax_, ay), gid="direction",
                    arrowprops={"arrowstyle": "-|>", "color": "w", "lw": 1.5, "alpha": 0.8})
        ax.text(0.96 * width, 0.08 * height, "arrow: direction of travel", color="w", ha="right",
                fontsize=8, va="top")
    if title:
        ax.text(0.5 * width, 0.03 * height, title, color="w", ha="center", va="top", fontsize=9)
    key = fig.add_axes((0.2, 0.4 * KEY_BAND_PX / total, 0.6, 0.18 * KEY_BAND_PX / total))
    cmap = matplotlib.colormaps["viridis"]
    n = max(2, len(times_s))
    colours = ListedColormap([cmap(0.1 + 0.8 * (1.0 - i / (n - 1))) for i in range(n)])
    t0, t1 = float(times_s[0]), float(times_s[-1]) if len(times_s) > 1 else float(times_s[0]) + 1e-3
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(Normalize(t0, t1), colours), cax=key, orientation="horizontal")
    bar.ax.xaxis.set_label_position("top")
    bar.set_label(f"sim time [s] of each snapshot (every {(t1 - t0) / max(1, len(times_s) - 1):.3g} s)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    return fig


def write_snapshots(path: Path, world: str, gait: GaitParams, *, seconds: float | None = None,
                    every_s: float = SNAPSHOT_EVERY_S, settle_s: float = 2.0, camera: str = "top",
                    width: int = 1200, height: int = 400, console: Console | None = None,
                    spec: RobotSpec | None = None) -> int:
    """The body every ``every_s`` over ``seconds`` (after ``settle_s``) on one PNG at ``path``; returns the count.

    ``seconds`` None: one period of the gait, rounded up to whole snapshot steps (10 snapshots at 1 Hz);
    where the body travels further than READABLE_TRAVEL_BODY_LENGTHS in it, the steps are shortened to keep
    it that long. The image gets a scale bar, the direction of travel and a time key (:func:`annotate_strip`).
    """

    default_span = seconds is None
    if seconds is None:
        seconds = math.ceil(1.0 / gait.frequency_hz / every_s - 1e-9) * every_s if gait.frequency_hz > 0 else 1.2
    if camera not in SNAPSHOT_CAMERAS:
        raise ValueError(f"camera = {camera!r}, allowed: {', '.join(SNAPSHOT_CAMERAS)}")
    if not (0.0 <= seconds <= SNAPSHOT_SPAN_MAX_S and EVERY_RANGE_S[0] <= every_s <= EVERY_RANGE_S[1]
            and 0.0 <= settle_s <= SECONDS_MAX_S):
        raise ValueError(f"seconds = {seconds!r} (0..{SNAPSHOT_SPAN_MAX_S:g} s), every = {every_s!r} "
                         f"({EVERY_RANGE_S[0]:g}..{EVERY_RANGE_S[1]:g} s), settle = {settle_s!r} (0..{SECONDS_MAX_S:g} s)")
    _check_size(width, height)
    n = math.floor(seconds / every_s + 1e-9) + 1
    path.parent.mkdir(parents=True, exist_ok=True)  # a report's snapshots/ folder; the CLI checked -o's folder
    _check_output(path, SNAPSHOT_SUFFIXES)
    with _progress(console) as progress:
        times = [settle_s + i * every_s for i in range(n)]
        rec = record(world, gait, times, progress, spec)
        travel = _travel_m(rec)
        if default_span and travel > READABLE_TRAVEL_BODY_LENGTHS * BODY_LENGTH_M:
            every_s = max(EVERY_RANGE_S[0], every_s * READABLE_TRAVEL_BODY_LENGTHS * BODY_LENGTH_M / travel)
            rec = record(world, gait, [settle_s + i * every_s for i in range(n)], progress, spec)
        render_snapshots(path, rec, camera=camera, width=width, height=height, progress=progress)
    return n


def _travel_m(rec: Recording) -> float:
    """How far the robot's bodies spread over a recording, along the ground's larger axis [m]."""
    model = mujoco.MjModel.from_xml_string(rec.mjcf)
    data = mujoco.MjData(model)
    points = []
    for q in rec.qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        points.append(data.xpos[1:, :2].copy())
    return float(np.ptp(np.concatenate(points), axis=0).max())


def render_snapshots(path: Path, rec: Recording, *, camera: str, width: int, height: int,
                     progress: Progress) -> None:
    """Every pose of a recording (any robot's model and its qpos) on one PNG at ``path`` (seed fig. 7 style),
    with a scale bar, the direction of travel and a time key (:func:`annotate_strip`)."""
    import matplotlib.pyplot as plt

    stage = Stage(rec.mjcf, width, height)
    try:
        centres = _trajectory_centres(stage, rec.qpos)
        fovy = float(stage.model.vis.global_.fovy)
        cam = framing(camera, centres, width / height, fovy)
        background = stage.render(cam, robot=False).copy()
        task = progress.add_task(f"rendering {path.name}", total=len(rec.qpos))
        frames = []
        for q in rec.qpos:
            stage.pose(q)
            frames.append(stage.render(cam).copy())
            progress.advance(task)
    finally:
        stage.close()
    per_body = len(centres) // len(rec.qpos)
    mean = centres.reshape(len(rec.qpos), per_body, 3).mean(axis=1)
    ends = image_projection(cam, width, height, fovy)(mean[[0, -1]])
    moved = float(np.hypot(*(ends[1] - ends[0])))
    metres_per_px = math.tan(math.radians(fovy) / 2) * cam.distance / (height / 2)
    fig = annotate_strip(composite(background, frames), rec.times_s,
                         metres_per_px, (tuple(ends[0]), tuple(ends[1])) if moved > 8 else None)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def best_gait_media(folder: Path, world: str, frequency_hz: float, best: dict, *, seconds: float = 6.0,
                    console: Console | None = None, spec: RobotSpec | None = None) -> list[Path]:
    """A short follow-camera clip (``best.mp4``) and a snapshot strip (``best_snapshots.png``) of a run's best gait.

    ``best`` is a summary's best evaluation (``amplitude_deg``, ``phase_lag``, ``amplitude_gain``). Small
    sizes: a run folder's preview, not a figure.
    """
    gait = gait_of(math.radians(best["amplitude_deg"]), best["phase_lag"], best["amplitude_gain"], frequency_hz)
    video, strip = folder / "best.mp4", folder / "best_snapshots.png"
    write_video(video, world, gait, seconds=seconds, fps=10.0, camera="follow", width=240, height=180,
                console=console, spec=spec)
    write_snapshots(strip, world, gait, width=600, height=200, console=console, spec=spec)
    return [video, strip]


# --- the commands ----------------------------------------------------------------------------------------
def run_video(args: argparse.Namespace) -> int:
    out = Path(args.output)
    n = write_video(out, args.world, gait_of(*args.gait, args.frequency), seconds=args.seconds, fps=args.fps, settle_s=args.settle,
                    camera=args.camera, width=args.width, height=args.height, spec=load_preset(args.preset).spec)
    print(f"{out}: {n} frames at {args.fps:g} fps ({args.width} x {args.height}, camera {args.camera})")
    return 0


def run_snapshots(args: argparse.Namespace) -> int:
    out = Path(args.output)
    n = write_snapshots(out, args.world, gait_of(*args.gait, args.frequency), seconds=args.seconds, every_s=args.every,
                        settle_s=args.settle, camera=args.camera, width=args.width, height=args.height,
                        spec=load_preset(args.preset).spec)
    print(f"{out}: {n} snapshots every {args.every:g} s ({args.width} x {args.height}, camera {args.camera})")
    return 0


def write_walk_media(video: Path, strip: Path, mjcf: str, times_s: NDArray[np.float64], qpos: NDArray[np.float64],
                     strip_times_s: Sequence[float], *, console: Console | None = None,
                     video_size: tuple[int, int] = (480, 360), strip_size: tuple[int, int] = (1200, 400)) -> None:
    """A recorded walk of any robot (``mjcf``'s model, ``qpos`` at ``times_s``, evenly spaced): a follow-camera
    video of every pose and a side-view strip of the poses nearest ``strip_times_s``."""
    picks = list(dict.fromkeys(int(np.argmin(np.abs(times_s - t))) for t in strip_times_s))
    fps = 1.0 / float(times_s[1] - times_s[0]) if len(times_s) > 1 else 1.0
    with Progress(console=console or Console(stderr=True), transient=True) as progress:
        render_video(video, Recording(mjcf, times_s, qpos), fps=fps, camera="follow", width=video_size[0],
                     height=video_size[1], progress=progress)
        render_snapshots(strip, Recording(mjcf, times_s[picks], qpos[picks]), camera="side", width=strip_size[0],
                         height=strip_size[1], progress=progress)
