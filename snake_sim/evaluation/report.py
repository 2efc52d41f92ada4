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
What snake-sim writes: report.json, plots, the head-camera video, the comparison page.

report.json (schema 'snake_sim.evaluation.report/1') holds the metrics at the top level under the
keys of snake_sim.evaluation.metrics.KEYS (dotted paths, e.g. head_yaw_rate_deg_s.peak), plus
'window', 'params' (gait, sim, run) and 'files'. Figures that do not exist for a run
(no camera, no full cycle) are null.
"""

import dataclasses
import json
import math
import os

import numpy as np

from snake_sim.evaluation.metrics import get_key, KEYS, lowpass

SCHEMA = 'snake_sim.evaluation.report/1'
# The figures a correction is meant to cut: the comparison gives their ratio.
RATIO_KEYS = ('head_yaw_rate_deg_s', 'camera_shift_px_per_frame', 'camera_yaw_vs_travel_deg')
VIDEO_SCALE = 2


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    return x


def report_dict(result, run_info=None, files=None):
    """Return the report of an EpisodeResult as a JSON-ready dict."""
    out = {'schema': SCHEMA}
    out.update(result.metrics)
    out['params'] = {'gait': dataclasses.asdict(result.gait_params),
                     'sim': result.sim_params.to_dict(),
                     'run': dict(run_info or {}, duration_s=result.duration_s,
                                 steps=result.steps)}
    out['files'] = dict(files or {})
    return _clean(out)


def write_json(path, data):
    """Write data as pretty JSON (NaN and inf as null)."""
    with open(path, 'w') as f:
        json.dump(_clean(data), f, indent=2, sort_keys=False)
        f.write('\n')


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_yaw_rate(results, path):
    """Plot the head's yaw rate (10 Hz low-pass) against time; results: {label: result}."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for label, r in results.items():
        s = r.series
        rate = lowpass(s['head_yaw_rate'], r.sim_params.physics_rate_hz)
        peak = get_key(r.metrics, 'head_yaw_rate_deg_s.peak')
        text = f'{label} (peak {peak:.1f} deg/s)' if peak is not None else label
        ax.plot(s['t'], np.degrees(rate), lw=1.2, label=text)
    w = next(iter(results.values())).metrics['window']
    ax.axvspan(w['start_s'], w['end_s'], color='0.9', zorder=0, label='metrics window')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('head yaw rate (deg/s)')
    ax.set_title('Head yaw rate')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper right', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_paths(results, path):
    """Plot the top view of the head and tail paths (and the body's centre of mass)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    for k, (label, r) in enumerate(results.items()):
        s = r.series
        colour = f'C{k}'
        ax.plot(s['head_xyz'][:, 0], s['head_xyz'][:, 1], color=colour, lw=1.2,
                label=f'{label}: head')
        ax.plot(s['tail_xy'][:, 0], s['tail_xy'][:, 1], color=colour, lw=0.8, ls='--',
                label=f'{label}: tail')
        ax.plot(s['com_xy'][:, 0], s['com_xy'][:, 1], color=colour, lw=0.6, ls=':',
                label=f'{label}: centre of mass')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title('Top view')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_video(frames_list, labels, fps, path):
    """
    Write frames (one list per panel, side by side) as an mp4 (MPEG-4 Part 2, 'mp4v').

    Returns the path written, or None when OpenCV has no encoder for it.
    """
    import cv2
    n = min(len(f) for f in frames_list)
    if n == 0:
        return None
    h, w = frames_list[0][0].shape[:2]
    H, W = h * VIDEO_SCALE, w * VIDEO_SCALE
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*'mp4v'), float(fps),
                             (W * len(frames_list), H))
    if not writer.isOpened():
        return None
    try:
        for i in range(n):
            panels = []
            for frames, label in zip(frames_list, labels):
                img = cv2.resize(cv2.cvtColor(frames[i], cv2.COLOR_RGB2BGR), (W, H),
                                 interpolation=cv2.INTER_NEAREST)
                if label:
                    cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                                (0, 0, 0), 2, cv2.LINE_AA)
                    cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                                (255, 255, 255), 1, cv2.LINE_AA)
                panels.append(img)
            writer.write(np.hstack(panels))
    finally:
        writer.release()
    return path


def write_run(result, out_dir, run_info=None, label='', bag=True, video=True,
              bag_compression='none'):
    """
    Write one run's report.json, plots, video and bag into out_dir; returns the report.

    The bag needs a run with record_topics=True; bag_compression: 'none' or 'zstd'.
    """
    os.makedirs(out_dir, exist_ok=True)
    files = {}
    plot_yaw_rate({label or 'run': result}, os.path.join(out_dir, 'head_yaw_rate.png'))
    files['head_yaw_rate_plot'] = 'head_yaw_rate.png'
    plot_paths({label or 'run': result}, os.path.join(out_dir, 'paths.png'))
    files['paths_plot'] = 'paths.png'
    if video and result.frames:
        written = write_video([result.frames], [label], result.sim_params.camera_rate_hz,
                              os.path.join(out_dir, 'head_camera.mp4'))
        if written:
            files['head_camera_video'] = 'head_camera.mp4'
    if bag:
        from snake_sim.replay.bag import write_bag
        bag_dir = os.path.join(out_dir, 'bag')
        _remove_old_bag(bag_dir)
        write_bag(result, bag_dir, compression=bag_compression)
        files['rosbag2_mcap'] = 'bag'
    report = report_dict(result, run_info, files)
    write_json(os.path.join(out_dir, 'report.json'), report)
    return report


def _remove_old_bag(bag_dir):
    # Only ever a bag this program wrote: a folder holding metadata.yaml and .mcap files.
    if not os.path.isdir(bag_dir):
        return
    names = os.listdir(bag_dir)
    if not all(n == 'metadata.yaml' or n.endswith('.mcap') for n in names):
        raise FileExistsError(f'{bag_dir} exists and holds other files: move it away')
    for n in names:
        os.remove(os.path.join(bag_dir, n))
    os.rmdir(bag_dir)


def _ratio(a, b):
    if a is None or b is None or b == 0:
        return None
    return a / b


def write_compare(results, reports, out_dir, video=True):
    """
    Write the comparison of {label: result}: overlaid plots, side-by-side video, table.

    The first label is the baseline (uncorrected); ratios (of the head and camera figures,
    RATIO_KEYS) are baseline / other, so 8.0 means the other run has an eighth of the
    baseline's figure. Returns the summary dict.
    """
    os.makedirs(out_dir, exist_ok=True)
    labels = list(results)
    plot_yaw_rate(results, os.path.join(out_dir, 'head_yaw_rate.png'))
    plot_paths(results, os.path.join(out_dir, 'paths.png'))
    files = {'head_yaw_rate_plot': 'head_yaw_rate.png', 'paths_plot': 'paths.png'}
    first = results[labels[0]]
    if video and all(r.frames for r in results.values()):
        written = write_video([results[k].frames for k in labels], labels,
                              first.sim_params.camera_rate_hz,
                              os.path.join(out_dir, 'camera_side_by_side.mp4'))
        if written:
            files['camera_side_by_side_video'] = 'camera_side_by_side.mp4'
    table = {}
    for key in KEYS:
        row = {k: get_key(reports[k], key) for k in labels}
        row['ratio'] = (_ratio(row[labels[0]], row[labels[-1]])
                        if key.split('.')[0] in RATIO_KEYS else None)
        table[key] = row
    summary = {'schema': SCHEMA + '/compare', 'runs': labels,
               'reports': {k: f'../{k}/report.json' for k in labels},
               'table': table, 'files': files}
    write_json(os.path.join(out_dir, 'report.json'), summary)
    _write_index(out_dir, labels, table, files, reports)
    return _clean(summary)


def _fmt(x):
    if x is None:
        return '-'
    if abs(x) >= 100:
        return f'{x:.1f}'
    if abs(x) >= 1:
        return f'{x:.2f}'
    return f'{x:.3f}'


def _run_label(k, reports):
    mode = reports[k]['params']['gait']['head_correction']
    return f'`{k}` (head_correction = {mode})'


def _write_index(out_dir, labels, table, files, reports):
    gait = reports[labels[-1]]['params']['gait']
    run = reports[labels[-1]]['params']['run']
    alpha_deg = math.degrees(gait['alpha'])
    gamma_deg = math.degrees(gait['gamma'])
    win = reports[labels[0]]['window']
    lines = ['# Head correction: side by side', '',
             f'Gait: {gait["gait"]}, omega = {gait["omega"]:.4g} rad/s, alpha = '
             f'{alpha_deg:.4g} deg, kn = {gait["kn"]:g}, gamma = {gamma_deg:.3g} deg, '
             f'n = {gait["n_segments"]}; {run["duration_s"]:g} s of simulated time per run.',
             'Runs: ' + ', '.join(_run_label(k, reports) for k in labels) + '.',
             '',
             f'Metrics over whole steady gait cycles after the ramp ({win["cycles"]} cycles, '
             f'{win["start_s"]:.2f} s to {win["end_s"]:.2f} s); ratio = {labels[0]} / '
             f'{labels[-1]}.', '',
             '| metric | ' + ' | '.join(labels) + ' | ratio |',
             '|---|' + '---|' * (len(labels) + 1)]
    for key, row in table.items():
        lines.append(f'| `{key}` | ' + ' | '.join(_fmt(row[k]) for k in labels)
                     + f" | {_fmt(row['ratio'])} |")
    lines += ['', '## Plots', '', '![head yaw rate](head_yaw_rate.png)', '',
              '![top view](paths.png)', '']
    if 'camera_side_by_side_video' in files:
        lines += ['## Head camera', '',
                  f'[camera_side_by_side.mp4](camera_side_by_side.mp4): {labels[0]} left, '
                  f'{labels[-1]} right.', '']
    lines += ['## Each run', '']
    for k in labels:
        f = reports[k]['files']
        extra = ', '.join(f'[{v}](../{k}/{v})' for v in f.values())
        lines.append(f'- `{k}`: [report.json](../{k}/report.json), {extra}')
    lines += ['', 'Replay a run in ROS tools: `ros2 bag play --clock results/<run>/bag` '
              '(topics under /snake, TF on /tf).', '']
    with open(os.path.join(out_dir, 'index.md'), 'w') as f:
        f.write('\n'.join(lines))
