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
Every gait on the ground it is meant for: speed, direction, effort; plots and videos.

    from snake_sim.evaluation.gait_survey import measure_gait
    m = measure_gait('sidewinding')   # in process (the nodes' loops), PyBullet DIRECT
    m.speed_m_s, m.body_lengths_per_cycle, m.direction_deg, m.turn_deg_per_cycle

    python -m snake_sim.evaluation.gait_survey --out results/gaits    # (make demo-gaits)

writes gaits_top_view.png (the path and body outlines of every gait, side by side),
gaits_top_view.mp4 (a top-view video of every gait, side by side), gaits.md (the table
of docs/gait.md) and gaits.json. Directions are in the snake's own frame (the mean heading
of its segments): 0 deg is straight ahead (head first), +90 deg its left; turning is
counter-clockwise positive.
"""

import json
import math
import os
import sys
import typing

import numpy as np

from snake_common.cli_support import ArgumentParser
from snake_description.urdf import HORN_MASS_KG
from snake_gait.gaits import gait_names
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.params import GRAVITY_M_S2, SimParams

# Where each gait works. Serpentine needs the wheels' anisotropic grip; sidewinding, rolling
# and turning in place need a ground without wheels (the wheels would resist the broadside
# motion they make), as does the caterpillar gait (its lifted segments).
GAIT_GROUNDS = {'serpentine': 'wheels', 'caterpillar': 'isotropic', 'sidewinding': 'isotropic',
                'rolling': 'isotropic', 'turn_in_place': 'isotropic'}
# The settings each gait is measured at (omega rad/s, alpha rad) and what it should do.
# Rolling's alpha is small: alpha on all 8 joints bends the body by 8 alpha (1.6 rad), an
# arc that rolls; at 0.6 the body curls past a half circle and tumbles instead.
GAIT_SETTINGS = {
    'serpentine': {'omega': 1.25 * math.pi, 'alpha': 0.7163},     # the thesis gait
    'caterpillar': {'omega': math.pi, 'alpha': math.radians(30.0)},
    'sidewinding': {'omega': math.pi, 'alpha': 0.6},
    'rolling': {'omega': math.pi, 'alpha': 0.2},
    'turn_in_place': {'omega': math.pi, 'alpha': 0.6},
}
EXPECTED_MOTION = {'serpentine': 'forward', 'caterpillar': 'forward', 'sidewinding': 'left',
                   'rolling': 'left', 'turn_in_place': 'turns left (counter-clockwise)'}
RAMP = {'omega_accel_rad_s2': 20.0, 'alpha_rate_rad_s': 2.0}   # quick start: short runs
DURATION_S = 8.0
WARMUP_S = 3.0


class GaitMeasurement(typing.NamedTuple):
    """
    One gait measured over the steady part of a run.

    speed_m_s: the centre of mass's displacement over the window in the snake's own frame
    (summed step by step in the frame of its mean segment heading) / the window's time;
    body_lengths_per_cycle: that displacement per gait cycle / the body length;
    direction_deg: of that displacement in the snake's frame (0 ahead, 90 left);
    turn_deg_per_cycle: the body's yaw change per cycle (counter-clockwise positive);
    joint_power_w: mean of sum |torque x joint speed| over the joints (the servos' work);
    cost_of_transport: that work / (weight x displacement), None when the gait hardly moves.
    """

    gait: str
    ground: str
    omega: float
    alpha: float
    speed_m_s: float
    body_lengths_per_cycle: float
    direction_deg: float
    turn_deg_per_cycle: float
    joint_power_w: float
    cost_of_transport: typing.Optional[float]
    cycles: float
    result: object


def gait_params_for(gait, **overrides):
    """Return the GaitParams a gait is measured with (GAIT_SETTINGS, quick ramps)."""
    values: dict = dict(GAIT_SETTINGS.get(gait, {'omega': math.pi, 'alpha': 0.5}))
    values.update(RAMP)
    values.update(overrides)
    return GaitParams(gait=gait, **values)


def measure_gait(gait, duration_s=DURATION_S, warmup_s=WARMUP_S, sim_params=None,
                 **gait_overrides):
    """
    Run gait on its ground (GAIT_GROUNDS) in process and return a GaitMeasurement.

    The run is run_episode(pipeline=True): gait_node's and sim_node's loops, the ideal
    command path.

    gait_overrides: GaitParams fields (omega, alpha, sidewinding_phase_offset_rad, ...);
    sim_params: a SimParams (default: the gait's ground). The window is warmup_s to the end.
    Raises ValueError for bad arguments.
    """
    gp = gait_params_for(gait, **gait_overrides)
    sp = sim_params if sim_params is not None else SimParams(
        n_segments=gp.n_segments, ground=GAIT_GROUNDS.get(gait, 'isotropic'))
    if not 0.0 <= warmup_s < duration_s:
        raise ValueError(f'warmup_s = {warmup_s!r} is not allowed: it must be in [0, '
                         f'duration_s = {duration_s!r})')
    # The nodes' own loops: gait_node's at its 50 Hz, sim_node's in lockstep (the ideal
    # command path), as snake-sim --pipeline and the launch files run them.
    res = run_episode(gp, sp, duration_s, pipeline=True)
    s = res.series
    t = s['t']
    i0 = int(np.searchsorted(t, warmup_s))
    span = float(t[-1] - t[i0])
    # The centre of mass's displacement in the snake's own frame (its virtual chassis, the
    # mean segment heading), step by step: a slow drift of heading does not bend it.
    yaw = np.unwrap(s['body_yaw'])
    step = np.diff(s['com_xy'][i0:], axis=0)
    c, sn = np.cos(yaw[i0:-1]), np.sin(yaw[i0:-1])
    ahead = float((step[:, 0] * c + step[:, 1] * sn).sum())
    left = float((-step[:, 0] * sn + step[:, 1] * c).sum())
    dist = math.hypot(ahead, left)
    cycles = span * abs(gp.omega) / (2.0 * math.pi)
    # The servos' work: sum |torque x joint speed| at every physics step of the window.
    power = np.abs(s['joint_efforts'][i0:] * s['joint_velocities'][i0:]).sum(axis=1)
    mean_power = float(power.mean()) if power.size else 0.0
    weight = mass_kg(sp) * GRAVITY_M_S2
    moved = cycles > 0 and dist / cycles / sp.body_length_m >= 0.05
    return GaitMeasurement(
        gait, sp.ground, gp.omega, gp.alpha, dist / span,
        dist / cycles / sp.body_length_m if cycles > 0 else 0.0,
        math.degrees(math.atan2(left, ahead)),
        math.degrees(yaw[-1] - yaw[i0]) / cycles if cycles > 0 else 0.0,
        mean_power, mean_power * span / (weight * dist) if moved else None, cycles, res)


def mass_kg(sp):
    """Return the simulated snake's mass, kg: its segments and the servo horns."""
    return sp.n_segments * sp.segment_mass_kg + 2 * (sp.n_segments - 1) * HORN_MASS_KG


def _segments_top(series, i):
    return series['seg_xyz'][i, :, :2]


def plot_top_views(measurements, path):
    """
    Plot each gait's centre-of-mass path and body outlines (every 1 s), side by side.

    Every panel has the same scale (the same metres per inch on both axes, the span of the
    widest panel), so the gaits' distances compare at a glance; axes in m.
    """
    from snake_sim.evaluation.report import _pyplot
    plt = _pyplot()
    n = len(measurements)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.9), squeeze=False)
    boxes = []
    for m in measurements:
        s = m.result.series
        xy = np.concatenate([s['seg_xyz'][:, :, :2].reshape(-1, 2), s['com_xy']])
        boxes.append((xy.min(axis=0), xy.max(axis=0)))
    half = 0.55 * max(float((hi - lo).max()) for lo, hi in boxes)   # 10 % margin
    for k, (ax, m, (lo, hi)) in enumerate(zip(axes[0], measurements, boxes)):
        s = m.result.series
        t = s['t']
        for j, i in enumerate(np.searchsorted(t, np.arange(0.0, t[-1] + 1e-9, 1.0))):
            i = min(i, len(t) - 1)
            xy = _segments_top(s, i)
            shade = 0.8 - 0.7 * j / max(1.0, t[-1])
            ax.plot(xy[:, 0], xy[:, 1], '-', color=str(shade), lw=1.5)
            ax.plot(xy[0, 0], xy[0, 1], 'o', color='C3', ms=2.5)
        ax.plot(s['com_xy'][:, 0], s['com_xy'][:, 1], color='C0', lw=1.0)
        cx, cy = (lo + hi) / 2.0
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half, cy + half)
        ax.set_aspect('equal', adjustable='box')
        ax.set_xlabel('x (m)', fontsize=8)
        if k == 0:
            ax.set_ylabel('y (m)', fontsize=8)
        ax.set_title(f'{m.gait} ({m.ground})\n{m.speed_m_s:.3f} m/s, '
                     f'{m.body_lengths_per_cycle:.2f} BL/cycle', fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    fig.suptitle('Top view, every panel to the same scale: body every 1 s (light to dark), '
                 'head red, centre of mass blue', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def top_view_frames(result, fps=15.0, size_px=200, span_m=2.0):
    """Return top-view RGB frames (size_px square) of a run, the view following the snake."""
    import cv2
    s = result.series
    t = s['t']
    px_per_m = size_px / span_m
    frames = []
    centre = s['com_xy'][0]
    for i in np.searchsorted(t, np.arange(0.0, t[-1], 1.0 / fps)):
        i = min(i, len(t) - 1)
        centre = s['com_xy'][i] if np.abs(s['com_xy'][i] - centre).max() > span_m / 4 else \
            centre
        img = np.full((size_px, size_px, 3), 235, np.uint8)
        for g in np.arange(-span_m, span_m + 1e-9, 0.25):     # a 0.25 m grid, fixed to ground
            for axis in (0, 1):
                v = int(round((math.floor(centre[axis] / 0.25) * 0.25 + g - centre[axis])
                              * px_per_m + size_px / 2))
                if axis == 0:
                    cv2.line(img, (v, 0), (v, size_px), (210, 210, 210), 1)
                else:
                    cv2.line(img, (0, size_px - v), (size_px, size_px - v), (210, 210, 210), 1)
        xy = (s['seg_xyz'][i, :, :2] - centre) * px_per_m
        pts = np.stack([xy[:, 0] + size_px / 2, size_px / 2 - xy[:, 1]], axis=1)
        pts = np.round(pts).astype(np.int32)
        z = s['seg_xyz'][i, :, 2]
        for k in range(len(pts) - 1):
            cv2.line(img, tuple(pts[k]), tuple(pts[k + 1]), (40, 90, 200), 4, cv2.LINE_AA)
        for k, p in enumerate(pts):
            lifted = z[k] > result.sim_params.segment_height_m * 0.75   # off the ground
            colour = (200, 60, 40) if k == 0 else ((250, 200, 60) if lifted else (40, 90, 200))
            cv2.circle(img, tuple(p), 4, colour, -1, cv2.LINE_AA)
        frames.append(img)
    return frames


def write_top_view_video(measurements, path, fps=15.0):
    """Write the top-view videos of every gait side by side (mp4); returns the path or None."""
    from snake_sim.evaluation.report import write_video
    frames = [top_view_frames(m.result, fps) for m in measurements]
    return write_video(frames, [m.gait for m in measurements], fps, path)


def table_rows(measurements):
    """Return the markdown table of measurements (docs/gait.md), one row per gait."""
    rows = ['| gait | ground | omega (rad/s) | alpha (rad) | speed (m/s) | body lengths per '
            'cycle | direction (deg; 0 ahead, 90 left) | turn (deg/cycle) | joint power (W) '
            '| cost of transport |',
            '|---|---|---|---|---|---|---|---|---|---|']
    for m in measurements:
        cot = f'{m.cost_of_transport:.2f}' if m.cost_of_transport is not None else 'n/a'
        rows.append(f'| {m.gait} | {m.ground} | {m.omega:.3f} | {m.alpha:.3f} | '
                    f'{m.speed_m_s:.3f} | {m.body_lengths_per_cycle:.3f} | '
                    f'{int(round(m.direction_deg)):+d} | {m.turn_deg_per_cycle:+.1f} | '
                    f'{m.joint_power_w:.2f} | {cot} |')
    return rows


def survey(gaits=None, duration_s=DURATION_S, warmup_s=WARMUP_S, other_ground=False):
    """
    Return a GaitMeasurement per gait (default: every registered gait).

    other_ground: measure each gait on the ground it is not meant for (wheels for the
    isotropic gaits and the other way round), to show where a gait does not work.
    """
    out = []
    for g in (gaits or gait_names()):
        sp = None
        if other_ground:
            own = GAIT_GROUNDS.get(g, 'isotropic')
            sp = SimParams(ground='isotropic' if own == 'wheels' else 'wheels')
        out.append(measure_gait(g, duration_s, warmup_s, sim_params=sp))
    return out


def main(argv=None):
    """Measure every gait and write the table, plot and video; returns the exit status."""
    ap = ArgumentParser(
        prog='python -m snake_sim.evaluation.gait_survey',
        description='Run every gait on its ground; write a top-view plot and video of all '
        'of them side by side, and the table of speed, direction and effort.')
    ap.add_argument('--out', default='results/gaits', help='output folder')
    ap.add_argument('--gaits', default=','.join(gait_names()),
                    help='comma-separated gaits (default: every registered gait)')
    ap.add_argument('--duration-s', dest='duration',
                    type=float, default=DURATION_S, help='s of sim time each')
    ap.add_argument('--no-video', action='store_true', help='no top-view video')
    args = ap.parse_args(argv)
    names = [g.strip() for g in args.gaits.split(',') if g.strip()]
    unknown = [g for g in names if g not in gait_names()]
    if unknown or args.duration <= WARMUP_S:
        ap.error(f'--gaits {unknown} are not registered gaits ({", ".join(gait_names())})'
                 if unknown else f'--duration-s must exceed the {WARMUP_S:g} s warm-up')
    os.makedirs(args.out, exist_ok=True)
    ms = survey(names, args.duration)
    rows = table_rows(ms)
    with open(os.path.join(args.out, 'gaits.md'), 'w') as f:
        f.write('\n'.join(rows) + '\n')
    with open(os.path.join(args.out, 'gaits.json'), 'w') as f:
        json.dump([{k: v for k, v in m._asdict().items() if k != 'result'} for m in ms], f,
                  indent=2)
    plot_top_views(ms, os.path.join(args.out, 'gaits_top_view.png'))
    if not args.no_video:
        video = write_top_view_video(ms, os.path.join(args.out, 'gaits_top_view.mp4'))
        if video is None:
            sys.stderr.write('gait_survey: warning: no video encoder (PyAV or OpenCV): no '
                             'video\n')
    print('\n'.join(rows))
    print(f'wrote {args.out}/gaits_top_view.png, gaits_top_view.mp4, gaits.md, gaits.json')
    return 0


if __name__ == '__main__':
    sys.exit(main())
