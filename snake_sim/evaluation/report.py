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
from snake_sim.evaluation.report_page import fmt as _fmt, learning_text, window_text
from snake_sim.evaluation.report_page import write_compare_page, write_run_page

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
    out: dict = {'schema': SCHEMA}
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


def plot_yaw_rate(results, path, windows=None):
    """
    Plot the head's yaw rate (10 Hz low-pass) against time; results: {label: result}.

    windows: {label: window dict} the metrics were taken over (default: each run's own),
    drawn as a bar under the curves in the run's colour. The legend sits below the axes, so
    that it covers no curve.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.6))
    for k, (label, r) in enumerate(results.items()):
        s = r.series
        rate = lowpass(s['head_yaw_rate'], r.sim_params.physics_rate_hz)
        w = (windows or {}).get(label, r.metrics['window'])
        peak = _peak_in(r, w)
        text = f'{label} (peak {peak:.1f} deg/s' if peak is not None else label
        if peak is not None:
            text += f' over {w["start_s"]:.2f}-{w["end_s"]:.2f} s, {w["cycles"]} cycles)'
        ax.plot(s['t'], np.degrees(rate), lw=1.2, color=f'C{k}', label=text)
    lo, hi = ax.get_ylim()
    for k, (label, r) in enumerate(results.items()):
        w = (windows or {}).get(label, r.metrics['window'])
        y = lo - (0.04 + 0.05 * k) * (hi - lo)
        ax.plot([w['start_s'], w['end_s']], [y, y], color=f'C{k}', lw=4, solid_capstyle='butt')
    ax.set_ylim(lo - (0.06 + 0.05 * len(results)) * (hi - lo), hi)
    _finish(plt, fig, ax, path, 'time (s); bars: the metrics window of each run',
            'head yaw rate (deg/s)', 'Head yaw rate')


def _finish(plt, fig, ax, path, xlabel, ylabel, title):
    # Labels, a grid, the legend below the axes (on no curve), saved and closed.
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(loc='upper center', bbox_to_anchor=(0.5, -0.16), ncol=1, fontsize=8,
              frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _peak_in(result, window):
    if window == result.metrics['window']:
        return get_key(result.metrics, 'head_yaw_rate_deg_s.peak')
    if not window.get('cycles'):
        return None
    t = result.series['t']
    sel = (t >= window['start_s'] - 1e-9) & (t <= window['end_s'] + 1e-9)
    if not sel.any():
        return None
    rate = lowpass(result.series['head_yaw_rate'], result.sim_params.physics_rate_hz)
    return float(np.degrees(np.abs(rate[sel]).max()))


LEARNING_FACTOR = 10.0


def learning(results, reference_peak=None):
    """
    Return the per-cycle peaks of each run and when the last one got LEARNING_FACTOR lower.

    results: {label: EpisodeResult}, the first the baseline (uncorrected). The reference is
    reference_peak (deg/s), by default the baseline's peak over its metrics window;
    'reached' is the first cycle of the last run from which every cycle's peak is at most
    reference / LEARNING_FACTOR (None if it does not get there), with its times and the
    ratio then; 'last_cycle' the same of the last cycle.
    """
    from snake_sim.evaluation.metrics import cycle_peaks, first_cycle_below
    labels = list(results)
    cycles = {}
    for label, r in results.items():
        start, end, peaks = cycle_peaks(r.series, r.gait_params.omega, r.gait_params.alpha,
                                        r.sim_params.physics_rate_hz)
        cycles[label] = {'start_s': start.tolist(), 'end_s': end.tolist(),
                         'peak_deg_s': peaks.tolist()}
    ref = reference_peak if reference_peak is not None else \
        get_key(results[labels[0]].metrics, 'head_yaw_rate_deg_s.peak')
    out = {'factor': LEARNING_FACTOR, 'reference_label': labels[0],
           'reference_peak_deg_s': ref, 'cycles': cycles, 'label': labels[-1],
           'reached': None, 'last_cycle': None}
    last = cycles[labels[-1]]
    if ref is None or not last['peak_deg_s']:
        return out
    peaks = last['peak_deg_s']
    out['last_cycle'] = {'start_s': last['start_s'][-1], 'end_s': last['end_s'][-1],
                         'peak_deg_s': peaks[-1],
                         'ratio': ref / peaks[-1] if peaks[-1] > 0 else None}
    i = first_cycle_below(peaks, ref / LEARNING_FACTOR)
    if i is not None:
        out['reached'] = {'cycle': i + 1, 'start_s': last['start_s'][i],
                          'end_s': last['end_s'][i], 'peak_deg_s': peaks[i],
                          'ratio': ref / peaks[i] if peaks[i] > 0 else None}
    return out


def plot_learning(info, path):
    """Plot each run's per-cycle peak head yaw rate against time, and the 10x point."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.6))
    for k, (label, c) in enumerate(info['cycles'].items()):
        if not c['peak_deg_s']:
            continue
        mid = [(a + b) / 2.0 for a, b in zip(c['start_s'], c['end_s'])]
        ax.plot(mid, c['peak_deg_s'], 'o-', color=f'C{k}', lw=1.2, ms=4,
                label=f'{label}: peak of each gait cycle')
    ref = info['reference_peak_deg_s']
    if ref is not None:
        limit = ref / info['factor']
        ax.axhline(limit, color='0.4', ls='--', lw=1,
                   label=f'{info["factor"]:g}x below the {info["reference_label"]} peak '
                   f'({ref:.1f} / {info["factor"]:g} = {limit:.1f} deg/s)')
    hit = info['reached']
    if hit is not None:
        ax.axvline(hit['start_s'], color='C3', lw=1)
        ax.plot([(hit['start_s'] + hit['end_s']) / 2.0], [hit['peak_deg_s']], 'o', ms=11,
                mfc='none', mec='C3', mew=2,
                label=f'{info["label"]}: {info["factor"]:g}x lower from cycle {hit["cycle"]} '
                f'on (it starts at t = {hit["start_s"]:.2f} s: the red line)')
    last = info['last_cycle']
    if last is not None and last['ratio']:
        mid = (last['start_s'] + last['end_s']) / 2.0
        ax.annotate(f'{last["ratio"]:.0f}x lower', (mid, last['peak_deg_s']),
                    textcoords='offset points', xytext=(0, 8), ha='center', fontsize=8)
    ax.set_yscale('log')
    _finish(plt, fig, ax, path,
            'time (s); each point: one whole gait cycle after the ramp, at its middle',
            'peak head yaw rate in the cycle (deg/s, log)',
            'Learning: the peak head yaw rate cycle by cycle')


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
    Write frames (one list per panel, side by side) as an MP4 (H.264, snake_sim.evaluation.video).

    Returns the path written, or None when there is nothing to write or no encoder.
    """
    import cv2
    from snake_sim.evaluation.video import write_mp4
    n = min(len(f) for f in frames_list)
    if n == 0:
        return None
    h, w = frames_list[0][0].shape[:2]
    H, W = h * VIDEO_SCALE, w * VIDEO_SCALE

    def composed():
        for i in range(n):
            panels = []
            for frames, label in zip(frames_list, labels):
                img = cv2.resize(np.ascontiguousarray(frames[i]), (W, H),
                                 interpolation=cv2.INTER_NEAREST)
                if label:
                    cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                                (0, 0, 0), 2, cv2.LINE_AA)
                    cv2.putText(img, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                                (255, 255, 255), 1, cv2.LINE_AA)
                panels.append(img)
            yield np.hstack(panels)

    return path if write_mp4(composed(), fps, path) else None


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
    write_run_page(out_dir, report, label)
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


def same_cycles(results):
    """
    Return {label: metrics} of each run over its last N whole steady cycles, N the fewest.

    Runs that start their gait at different times (the feedback mode first stands still to
    measure its gyro's bias) have windows of different lengths; cutting each to its last N
    cycles compares like with like. A run that already has N cycles keeps its metrics.
    Every run's window dict says where its own window lies.
    """
    from snake_sim.evaluation.metrics import compute_metrics
    n = min(r.metrics['window']['cycles'] for r in results.values())
    out = {}
    for label, r in results.items():
        w = r.metrics['window']
        if w['cycles'] == n:
            out[label] = r.metrics
            continue
        sp = r.sim_params
        m = compute_metrics(r.series, r.gait_params.omega, r.gait_params.alpha,
                            sp.body_length_m, sp.physics_rate_hz, r.frames, r.frame_times,
                            settle_cycles=w['settle_cycles'] + (w['cycles'] - n))
        for key in ('real_time_factor', 'wall_time_s'):
            m[key] = r.metrics.get(key)
        out[label] = m
    return out


def write_compare(results, reports, out_dir, video=True):
    """
    Write the comparison of {label: result}: overlaid plots, side-by-side video, table.

    The first label is the baseline (uncorrected); ratios (of the head and camera figures,
    RATIO_KEYS) are baseline / other, so 8.0 means the other run has an eighth of the
    baseline's figure. Every column is measured over the same number of whole steady
    cycles, the last of its run (same_cycles); the table says each column's window. Also
    plots the learning (per-cycle peaks, learning()). Returns the summary dict.
    """
    os.makedirs(out_dir, exist_ok=True)
    labels = list(results)
    metrics = same_cycles(results)
    windows = {k: metrics[k]['window'] for k in labels}
    plot_yaw_rate(results, os.path.join(out_dir, 'head_yaw_rate.png'), windows)
    plot_paths(results, os.path.join(out_dir, 'paths.png'))
    learned = learning(results, get_key(metrics[labels[0]], 'head_yaw_rate_deg_s.peak'))
    plot_learning(learned, os.path.join(out_dir, 'learning.png'))
    files = {'head_yaw_rate_plot': 'head_yaw_rate.png', 'learning_plot': 'learning.png',
             'paths_plot': 'paths.png'}
    first = results[labels[0]]
    if video and all(r.frames for r in results.values()):
        written = write_video([results[k].frames for k in labels], labels,
                              first.sim_params.camera_rate_hz,
                              os.path.join(out_dir, 'camera_side_by_side.mp4'))
        if written:
            files['camera_side_by_side_video'] = 'camera_side_by_side.mp4'
    table = {}
    for key in KEYS:
        row = {k: get_key(metrics[k], key) for k in labels}
        row['ratio'] = (_ratio(row[labels[0]], row[labels[-1]])
                        if key.split('.')[0] in RATIO_KEYS else None)
        table[key] = row
    summary = {'schema': SCHEMA + '/compare', 'runs': labels,
               'reports': {k: f'../{k}/report.json' for k in labels},
               'windows': windows, 'table': table, 'learning': learned, 'files': files}
    summary = _clean(summary)
    write_json(os.path.join(out_dir, 'report.json'), summary)
    _write_index(out_dir, labels, table, files, reports, windows, learned)
    write_compare_page(out_dir, summary, reports)
    return summary


def _run_label(k, reports):
    mode = reports[k]['params']['gait']['head_correction']
    return f'`{k}` (head_correction = {mode})'


def _write_index(out_dir, labels, table, files, reports, windows, learned):
    gait = reports[labels[-1]]['params']['gait']
    run = reports[labels[-1]]['params']['run']
    alpha_deg = math.degrees(gait['alpha'])
    gamma_deg = math.degrees(gait['gamma'])
    n_cycles = windows[labels[0]]['cycles']
    lines = ['# Head correction: side by side', '',
             f'Gait: {gait["gait"]}, omega = {gait["omega"]:.4g} rad/s, alpha = '
             f'{alpha_deg:.4g} deg, kn = {gait["kn"]:g}, gamma = {gamma_deg:.3g} deg, '
             f'n = {gait["n_segments"]}; {run["duration_s"]:g} s of simulated time per run.',
             'Runs: ' + ', '.join(_run_label(k, reports) for k in labels) + '.',
             '',
             f'Each column is measured over the last {n_cycles} whole steady gait cycles of '
             'its run (' + '; '.join(f'{k}: {window_text(windows[k])}' for k in labels)
             + '): each run ramps in from rest on its own clock (the feedback mode first '
             f'stands still to measure its gyro bias). Ratio = {labels[0]} / {labels[-1]}.',
             '',
             '| metric | ' + ' | '.join(labels) + ' | ratio |',
             '|---|' + '---|' * (len(labels) + 1),
             '| window | ' + ' | '.join(window_text(windows[k]) for k in labels) + ' | |']
    for key, row in table.items():
        lines.append(f'| `{key}` | ' + ' | '.join(_fmt(row[k]) for k in labels)
                     + f" | {_fmt(row['ratio'])} |")
    lines += ['', '## Plots', '']
    text = learning_text(learned)
    if text:
        lines += [f'Learning: {text}.', '']
    lines += ['![learning: per-cycle peak head yaw rate](learning.png)', '',
              '![head yaw rate](head_yaw_rate.png)', '', '![top view](paths.png)', '']
    if 'camera_side_by_side_video' in files:
        lines += ['## Head camera', '',
                  f'[camera_side_by_side.mp4](camera_side_by_side.mp4): {labels[0]} left, '
                  f'{labels[-1]} right.', '']
    lines += ['## Each run', '']
    for k in labels:
        f = reports[k]['files']
        extra = ', '.join(f'[{v}](../{k}/{v})' for v in f.values())
        lines.append(f'- `{k}`: [index.html](../{k}/index.html), '
                     f'[report.json](../{k}/report.json), {extra}')
    lines += ['', 'The same as a web page, with the videos inline: [index.html](index.html). '
              'Replay a run in ROS tools: `ros2 bag play --clock results/<run>/bag` '
              '(topics under /snake, TF on /tf).', '']
    with open(os.path.join(out_dir, 'index.md'), 'w') as f:
        f.write('\n'.join(lines))
