# Copyright 2026 snake_robot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The seek task in one process: find the red can with the head camera and drive to it.

    snake-sim --task seek --seed 3 --correction tuned --out results/seek
    snake-sim --task seek --can-distance-m 2.5 --can-bearing-deg 30 --correction off

    from snake_sim.evaluation.seek_task import SeekTask, run_seek
    result = run_seek(SeekTask(layout=random_layout(3), mode='feedback'))
    result.report['reached'], result.report['time_to_reach_s']

What runs is the ROS pipeline's loop (snake_sim.evaluation.episode.run_episode with
pipeline=True: the gait at 50 Hz on the modelled head IMU of the profile, realistic by
default, the servos following each command) plus what target_node and seek_node do: at the
gait ticks, the head camera rendered at camera_rate_hz and snake_seek's detector on the
frame, a found target's point (target_node's PointStamped, stamped with the frame's time)
into seek_node's own loop (snake_seek.loop.SeekLoop, with seek_node's settings); at that
loop's ticks, rate_hz on the sim clock (20 Hz by default, not every gait tick), its gait
command into the gait (omega, alpha, gamma, as gait/command would). The seek ticks due
before the next gait tick run after this gait tick's frame, and their command reaches the
gait at that next tick (a seek tick at the same time as a gait tick runs after it).
The seek is enabled at t = 0; the run ends a second after it reports 'arrived', or at
duration_s. Ground truth comes from the simulator: the can's true bearing from the head
camera and the true gap between the camera and the can's side.

report.json: reached (arrived, with the true gap within stop_distance_m +-
REACH_TOLERANCE_M, never touching the can), time_to_reach_s (from t = 0, the gait's
start-up included; gait_start_s: when the gait began to move), path_length_m (of the
body's centre of mass), detection_rate (frames with the target detected),
detection_rate_in_view (of the frames with the can truly inside the field of view),
bearing_error_deg (detections against the truth), detector_ms, final and least gap, time
in each state, the layout and parameters.
"""

import dataclasses
import math
import os
import sys
import time
import typing

import numpy as np

from snake_common.validation import in_range, one_of
from snake_seek.behaviour import SeekParams, STATES
from snake_seek.loop import SeekLoop
from snake_seek.node_settings import SeekNodeSettings
# snake_sim.physics.seek_scene (pybullet) is imported where it is used: snake-sim's parser imports
# this module for its options, and pybullet's import prints a banner.

MODES = ('off', 'kinematic', 'tuned', 'feedback')
CAN_DIAMETER_M = 0.066        # snake_sim.physics.seek_scene's can
DEFAULT_DURATION_S = 90.0
REACH_TOLERANCE_M = 0.15      # reached: the true gap at arrival within stop distance +- this
AFTER_ARRIVAL_S = 1.0         # the run goes on this long after arriving (it must stay put)
IN_VIEW_MARGIN_RAD = math.radians(2.0)   # 'in view': this far inside the image's edge


@dataclasses.dataclass(frozen=True)
class SeekTask:
    """
    One seek run: the scene, the gait's head correction, the sensors, the camera, the rules.

    layout: a snake_sim.physics.seek_scene.SeekLayout; mode: the head correction ('off',
    'kinematic', 'tuned', 'feedback'); profile: the sensor profile ('ideal' or a name in
    config/profiles); duration_s: the most sim time, s; camera_rate_hz, camera_width_px,
    camera_height_px: the head camera as the detector gets it; seek: SeekParams; node:
    seek_node's other settings (SeekNodeSettings: rate_hz, target_timeout_s; enabled, true
    here by default: the seek starts at t = 0); detector_config: the detector's YAML ('' =
    config/seek/red_can.yaml).
    """

    layout: typing.Any            # a snake_sim.physics.seek_scene.SeekLayout
    mode: str = 'tuned'
    profile: str = 'realistic'
    duration_s: float = DEFAULT_DURATION_S
    camera_rate_hz: float = 15.0
    camera_width_px: int = 160
    camera_height_px: int = 120
    seek: SeekParams = SeekParams()
    node: SeekNodeSettings = SeekNodeSettings(enabled=True)
    detector_config: str = ''

    def __post_init__(self):
        one_of('mode', self.mode, MODES)
        in_range('duration_s', self.duration_s, 0.0, 3600.0, low_open=True, unit='s')
        in_range('camera_rate_hz', self.camera_rate_hz, 0.5, 60.0, unit='Hz')

    def pipeline_run(self):
        """Return the PipelineRun (evaluation.pipeline) of this task's gait and sensors."""
        from snake_sim.evaluation.pipeline import PipelineRun
        return PipelineRun(mode=self.mode, profile=self.profile, warmup_s=0.0,
                           measure_s=self.duration_s)

    def gait_params(self):
        """Return the GaitParams: config/snake.yaml, this mode, at rest (seek drives omega)."""
        return self.pipeline_run().gait_params().replace(
            omega=0.0, alpha=self.seek.approach_alpha_rad)

    def sim_params(self):
        """Return the SimParams: the profile, the layout's start pose, the camera."""
        sp = self.pipeline_run().sim_params().replace(
            camera_width_px=self.camera_width_px, camera_height_px=self.camera_height_px,
            camera_rate_hz=self.camera_rate_hz)
        return self.layout.sim_params(sp)


@dataclasses.dataclass
class SeekResult:
    """What run_seek gives: the report dict, the annotated frames and the recorded path."""

    report: dict
    frames: list
    frame_times: np.ndarray
    path: dict


class _SeekRun:
    """The per-gait-tick work: camera, detector, seek_node's loop, gait command, ground truth."""

    def __init__(self, task, detector, record_frames, gait_rate_hz):
        self.task = task
        self.detector = detector
        self.seek = SeekLoop(task.seek, task.node)
        # seek_node's timer on the sim clock: ticks at whole periods, in integer ns.
        self.period_ns = int(round(1e9 * self.seek.period_s))
        self.next_tick_ns = self.period_ns
        self.gait_period_ns = int(round(1e9 / gait_rate_hz))     # on_step comes at its ticks
        self.record_frames = record_frames
        self.can_xy = task.layout.can_xy
        self.k = None
        self.frame_dt = 1.0 / task.camera_rate_hz
        self.next_frame_s = 0.0
        self.frames, self.frame_times = [], []
        self.rows = []           # per frame: t, found, bearing, truth, gap, detector ms
        self.ticks = []          # per tick: t, com x, y, head x, y, true gap, state index
        self.arrived_s = None
        self.arrived_gap_m = None
        self.half_fov = None
        self.gait_start_s = None

    def start(self, sim):
        from snake_seek.detector import draw_detection
        from snake_sim.physics.seek_scene import build_seek_scene, target_bearing_rad, target_gap_m
        from snake_sim.messages import camera_info_matrices
        self._truth = (target_bearing_rad, target_gap_m)
        self._draw = draw_detection
        build_seek_scene(sim.client, self.task.layout)
        p = sim.params
        self.k = np.array(camera_info_matrices(p.camera_width_px, p.camera_height_px,
                                               p.camera_hfov_rad)[0])
        self.half_fov = p.camera_hfov_rad / 2.0
        self.seek.start(0.0)

    def __call__(self, sim, out, gen):
        target_bearing_rad, target_gap_m = self._truth
        t = sim.time_s
        gap = target_gap_m(sim, self.can_xy)
        detection = None
        if t + 1e-9 >= self.next_frame_s:
            self.next_frame_s += self.frame_dt
            img = sim.render_camera()
            t0 = time.perf_counter()
            detection = self.detector.detect(img, self.k)
            ms = 1e3 * (time.perf_counter() - t0)
            truth = target_bearing_rad(sim, self.can_xy)
            self.rows.append((t, detection.found, detection.bearing_rad, truth, gap, ms,
                              detection.distance_m))
            if self.record_frames:
                self.frames.append(self._draw(img, detection))
                self.frame_times.append(t)
        if detection is not None and detection.found:
            # What target_node publishes (only found targets), stamped with the frame's time,
            # as seek_node unpacks it.
            stamp_ns = int(round(t * 1e9))
            x, y, z = (float(v) for v in detection.point_optical_m())
            self.seek.target(x, y, z, stamp_ns // 10**9, stamp_ns % 10**9, t)
        if self.gait_start_s is None and out.omega > 0.05:
            self.gait_start_s = t    # the gait's own start-up (e.g. the gyro bias wait) done
        # This gait tick's time: on_step comes at the /clock of the tick, the simulation at
        # its last physics step before it (sim_node's lockstep, snake_sim.physics.loop).
        g = self.gait_period_ns
        tick_ns = -(-(int(round(t * 1e9)) - 1) // g) * g
        while self.next_tick_ns < tick_ns + g:
            seek_s = self.next_tick_ns * 1e-9
            cmd = self.seek.tick(seek_s).command
            self.next_tick_ns += self.period_ns
            if cmd is not None:
                # gait/command into gait_node: applied from the gait's next tick.
                gen.command(omega=cmd.omega, alpha=cmd.alpha, gamma=cmd.gamma)
            if self.seek.state == 'arrived' and self.arrived_s is None:
                self.arrived_s, self.arrived_gap_m = seek_s, gap
        com = sim.com_position
        head = sim.head_position
        self.ticks.append((t, com[0], com[1], head[0], head[1], gap,
                           STATES.index(self.seek.state)))
        return self.arrived_s is not None and t >= self.arrived_s + AFTER_ARRIVAL_S


def run_seek(task, *, video=False, progress=None):
    """
    Run one seek task (a SeekTask) in process; returns a SeekResult.

    video: keep the annotated head-camera frames; progress: callable(fraction, sim_time_s,
    wall_time_s) as run_episode takes it.
    """
    from snake_common.resources import resolve
    from snake_seek.detector import load_detector
    from snake_sim.evaluation.episode import PIPELINE_COMMAND_RATE_HZ, run_episode
    detector = load_detector(resolve(task.detector_config, 'seek/red_can.yaml'))
    loop = _SeekRun(task, detector, video, PIPELINE_COMMAND_RATE_HZ)
    sp = task.sim_params()
    wall0 = time.perf_counter()
    res = run_episode(task.gait_params(), sp, task.duration_s, pipeline=True,
                      command_rate_hz=PIPELINE_COMMAND_RATE_HZ,
                      on_start=loop.start, on_step=loop, progress=progress,
                      metrics_fn=lambda series, frames, frame_times: {})
    wall = time.perf_counter() - wall0
    report = _report(task, loop, res.duration_s, wall, sp)
    path = dict(zip(('t', 'com_x', 'com_y', 'head_x', 'head_y', 'gap', 'state'),
                    np.array(loop.ticks).T))
    return SeekResult(report, loop.frames, np.array(loop.frame_times), path)


def _percentile(values, q):
    return float(np.percentile(values, q)) if len(values) else None


def _report(task, loop, sim_s, wall_s, sp):
    rows = np.array(loop.rows, dtype=float).reshape(-1, 7)
    ticks = np.array(loop.ticks, dtype=float).reshape(-1, 7)
    found = rows[:, 1] > 0.5
    # The can's angular half width: near it, part of it shows while its axis is outside.
    r = CAN_DIAMETER_M / 2.0
    half_width = np.arcsin(np.clip(r / np.maximum(rows[:, 4] + r, r), 0.0, 1.0))
    off_axis = np.abs(rows[:, 3])
    in_view = off_axis + half_width < loop.half_fov - IN_VIEW_MARGIN_RAD
    out_of_view = off_axis - half_width > loop.half_fov + IN_VIEW_MARGIN_RAD
    # Bearing error where the whole can is in the image (a can cut by the image's edge
    # shows its visible part's centre, by design).
    err = np.degrees(np.abs(rows[found & in_view, 2] - rows[found & in_view, 3]))
    stop = task.seek.stop_distance_m
    least = float(ticks[:, 5].min()) if len(ticks) else None
    # Reached: stopped at the set distance (within the tolerance), never touching the can.
    reached = (loop.arrived_s is not None
               and abs(loop.arrived_gap_m - stop) <= REACH_TOLERANCE_M
               and least is not None and least > 0.0)
    com = ticks[:, 1:3]
    path_m = float(np.sum(np.linalg.norm(np.diff(com, axis=0), axis=1))) if len(com) > 1 \
        else 0.0
    dt = np.diff(ticks[:, 0], append=ticks[-1, 0] + 0.02) if len(ticks) else np.zeros(0)
    state_s = {s: float(dt[ticks[:, 6] == i].sum()) for i, s in enumerate(STATES)}
    layout = task.layout
    return {
        'task': 'seek',
        'reached': bool(reached),
        'arrived': loop.arrived_s is not None,
        'time_to_reach_s': loop.arrived_s if reached else None,
        'arrived_at_s': loop.arrived_s,
        'gait_start_s': loop.gait_start_s,
        'gap_at_arrival_m': loop.arrived_gap_m,
        'final_gap_m': float(ticks[-1, 5]) if len(ticks) else None,
        'least_gap_m': least,
        'start_gap_m': float(layout.can_distance_m - CAN_DIAMETER_M / 2.0),
        'path_length_m': path_m,
        'frames': int(len(rows)),
        'detection_rate': float(found.mean()) if len(rows) else None,
        'detection_rate_in_view': float(found[in_view].mean()) if in_view.any() else None,
        'in_view_rate': float(in_view.mean()) if len(rows) else None,
        'false_detection_rate': float(found[out_of_view].mean()) if out_of_view.any()
        else None,
        'bearing_error_deg': {'p50': _percentile(err, 50), 'p95': _percentile(err, 95),
                              'rms': float(np.sqrt(np.mean(err ** 2))) if len(err) else None,
                              'max': float(err.max()) if len(err) else None},
        'detector_ms': {'p50': _percentile(rows[:, 5], 50), 'p99': _percentile(rows[:, 5], 99)},
        'state_time_s': state_s,
        'sim_time_s': sim_s,
        'wall_time_s': wall_s,
        'real_time_factor': sim_s / wall_s if wall_s > 0 else None,
        'layout': layout.to_dict(),
        'params': {'mode': task.mode, 'profile': task.profile, 'duration_s': task.duration_s,
                   'camera': {'rate_hz': task.camera_rate_hz, 'width_px': sp.camera_width_px,
                              'height_px': sp.camera_height_px,
                              'hfov_deg': math.degrees(sp.camera_hfov_rad)},
                   'seek': dataclasses.asdict(task.seek),
                   'seek_node': dataclasses.asdict(task.node),
                   'detector_config': task.detector_config or 'seek/red_can.yaml',
                   'reach_tolerance_m': REACH_TOLERANCE_M},
    }


def plot_path(result, task, path):
    """Plot the top view: the can, the distractors, the head and centre-of-mass paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle
    from snake_sim.physics.seek_scene import place
    layout = task.layout
    fig, ax = plt.subplots(figsize=(7, 6))
    for d in layout.distractors:
        x, y = place(layout.start, d.ahead_m, d.left_m)
        colour = d.rgba[:3]
        if d.shape == 'cylinder':
            ax.add_patch(Circle((x, y), d.size[0], color=colour, ec='k', lw=0.5))
        else:
            hx, hy = d.size[0], d.size[1]
            ax.add_patch(Rectangle((x - hx, y - hy), 2 * hx, 2 * hy, color=colour, ec='k',
                                   lw=0.5, angle=0.0))
    cx, cy = layout.can_xy
    ax.add_patch(Circle((cx, cy), CAN_DIAMETER_M / 2.0, color='red', ec='k', lw=0.8,
                        label='can', zorder=3))
    ax.add_patch(Circle((cx, cy), CAN_DIAMETER_M / 2.0 + task.seek.stop_distance_m,
                        fill=False, ls=':', color='red', label='stop distance'))
    p = result.path
    if 't' in p:
        ax.plot(p['head_x'], p['head_y'], lw=0.8, color='C0', label='head')
        ax.plot(p['com_x'], p['com_y'], lw=1.5, color='C1', label='centre of mass')
        sx, sy, yaw = layout.start
        ax.annotate('', xy=(sx + 0.4 * math.cos(yaw), sy + 0.4 * math.sin(yaw)),
                    xytext=(sx, sy), arrowprops={'arrowstyle': '->', 'color': 'k'})
        for i, s in enumerate(STATES):
            m = p['state'] == i
            if s in ('search', 'lost') and m.any():
                ax.plot(p['com_x'][m], p['com_y'][m], '.', ms=1.5,
                        color='C2' if s == 'search' else 'C3', label=f'{s}')
    r = result.report
    verdict = (f"reached in {r['time_to_reach_s']:.1f} s" if r['reached'] else 'not reached')
    rate = 100 * (r['detection_rate'] or 0)
    ax.set_title(f'seek, correction {task.mode}: {verdict}, detected in {rate:.0f} % of '
                 'frames', fontsize=10)
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc='best')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_frame_strip(frames, frame_times, path, start_s, span_s=1.6, count=6, scale=2):
    """
    Write count annotated frames over span_s from start_s (s), side by side (a PNG).

    The default span is one gait cycle at 1.25 pi rad/s: the head's whole swing.
    """
    import cv2
    times = np.asarray(frame_times)
    want = start_s + np.linspace(0.0, span_s, count)
    idx = np.unique(np.clip(np.searchsorted(times, want), 0, len(frames) - 1))
    h, w = frames[0].shape[:2]
    panels = [cv2.resize(cv2.cvtColor(frames[i], cv2.COLOR_RGB2BGR), (w * scale, h * scale),
                         interpolation=cv2.INTER_NEAREST) for i in idx]
    cv2.imwrite(path, np.hstack(panels))


def write_seek(result, task, out_dir, video=True):
    """Write report.json, seek_path.png, camera_strip.png, head_camera.mp4; returns the report."""
    from snake_sim.evaluation.report import write_json, write_video
    os.makedirs(out_dir, exist_ok=True)
    files = {}
    plot_path(result, task, os.path.join(out_dir, 'seek_path.png'))
    files['path_plot'] = 'seek_path.png'
    if result.frames:
        # One gait cycle halfway to the can (or through the run).
        end = result.report['arrived_at_s'] or result.report['sim_time_s']
        write_frame_strip(result.frames, result.frame_times,
                          os.path.join(out_dir, 'camera_strip.png'), 0.5 * end)
        files['camera_strip'] = 'camera_strip.png'
    if video and result.frames:
        if write_video([result.frames], [f'seek {task.mode}'], task.camera_rate_hz,
                       os.path.join(out_dir, 'head_camera.mp4')):
            files['head_camera_video'] = 'head_camera.mp4'
    report = dict(result.report, files=files)
    write_json(os.path.join(out_dir, 'report.json'), report)
    return report


# ------------------------------------------------------------------ snake-sim --task seek
def add_seek_arguments(ap):
    """Add the seek task's options to snake-sim's parser."""
    g = ap.add_argument_group('seek task (--task seek)')
    g.add_argument('--seed', type=int, default=0,
                   help='seeded random scene: start pose, can 2-4 m away up to 60 deg off the '
                   'start heading, distractors (default 0)')
    g.add_argument('--can-distance-m', dest='can_distance', type=float, default=None,
                   help='put the can this far from the camera instead, m (with '
                   '--can-bearing-deg)')
    g.add_argument('--can-bearing-deg', dest='can_bearing', type=float, default=0.0,
                   help='its bearing off the start heading, deg, positive left (default 0)')
    g.add_argument('--seek-config', default='',
                   help='the detector YAML (default config/seek/red_can.yaml)')
    g.add_argument('--stop-distance-m', dest='stop_distance', type=float,
                   default=SeekParams.stop_distance_m,
                   help='stop this far from the can, m (default %(default)s)')
    g.add_argument('--seek-camera-rate-hz', dest='seek_camera_rate', type=float, default=15.0,
                   help='frames the detector gets per second (default 15)')
    g.add_argument('--seek-set', action='append', default=[], metavar='NAME=VALUE',
                   help='set a seek behaviour parameter (snake_seek.behaviour.SeekParams), '
                   'e.g. --seek-set turn_gain=1.2; repeatable')


def seek_params(overrides=(), **fields):
    """
    Return SeekParams from fields and 'name=value' overrides (numbers; ValueError naming them).

    Raises ValueError for an unknown name, a value that is not a number, or a value out of
    its range (SeekParams' own message).
    """
    names = {f.name: f.type for f in dataclasses.fields(SeekParams)}
    values = dict(fields)
    for item in overrides:
        name, sep, text = item.partition('=')
        name = name.strip()
        if not sep or name not in names:
            raise ValueError(f'--seek-set {item!r}: expected NAME=VALUE with NAME one of '
                             + ', '.join(names))
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f'--seek-set {item!r}: {text!r} is not a number') from None
        if names[name] in (int, 'int'):
            if value != int(value):
                raise ValueError(f'--seek-set {item!r}: {name} takes an integer')
            value = int(value)
        values[name] = value
    return SeekParams(**values)


def _given(argv, option):
    return any(a == option or a.startswith(option + '=') for a in (argv or sys.argv[1:]))


def task_from_args(args, parser, argv=None):
    """Return the SeekTask of snake-sim's arguments (parser.error for bad values)."""
    from snake_sim.physics.seek_scene import fixed_layout, random_layout
    try:
        if args.can_distance is not None:
            layout = fixed_layout(args.can_distance, math.radians(args.can_bearing),
                                  start=(0.0, 0.0, math.radians(args.start_heading)))
        else:
            layout = random_layout(args.seed)
        mode = args.correction or 'tuned'
        if mode not in MODES:
            raise ValueError(f'--correction {mode!r}: the seek task takes one of '
                             + ', '.join(MODES))
        w, h = (int(v) for v in args.camera_size.lower().split('x'))
        return SeekTask(
            layout=layout, mode=mode,
            profile=args.profile if _given(argv, '--profile') else 'realistic',
            duration_s=(args.duration if _given(argv, '--duration-s') or _given(argv, '--duration')
                        else DEFAULT_DURATION_S),
            camera_rate_hz=args.seek_camera_rate, camera_width_px=w, camera_height_px=h,
            seek=seek_params(args.seek_set, stop_distance_m=args.stop_distance),
            detector_config=args.seek_config)
    except (ValueError, FileNotFoundError) as e:
        parser.error(str(e))


def run_from_args(args, parser, argv=None):
    """Run snake-sim --task seek; returns the exit status (0 done, reached or not)."""
    task = task_from_args(args, parser, argv)
    label = f'seek {task.mode}'

    def progress(fraction, sim_t, wall_t):
        if not args.quiet:
            sys.stderr.write(f'[{label}] sim {sim_t:5.1f} s  wall {wall_t:5.1f} s\r'
                             if sys.stderr.isatty() else '')
    result = run_seek(task, video=not args.no_video, progress=progress)
    report = write_seek(result, task, args.out, video=not args.no_video)
    r = report
    if not args.quiet:
        sys.stderr.write(' ' * 50 + '\r' if sys.stderr.isatty() else '')
        verdict = (f"reached the can in {r['time_to_reach_s']:.1f} s" if r['reached']
                   else 'did not reach the can')
        sys.stderr.write(f"[{label}] {verdict} (path {r['path_length_m']:.2f} m, target "
                         f"detected in {100 * (r['detection_rate'] or 0):.0f} % of "
                         f"{r['frames']} frames; {r['sim_time_s']:.1f} s simulated in "
                         f"{r['wall_time_s']:.1f} s)\n")
    print(f"wrote {os.path.join(args.out, 'report.json')}")
    return 0
