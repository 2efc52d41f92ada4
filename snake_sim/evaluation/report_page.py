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
index.html beside each run's and each comparison's index.md: a page any browser shows.

The plots, the videos inline (<video controls>), the metrics table, the settings and the
path to the bag; self-contained: relative links to the files beside it, inline style, no
script and nothing fetched from elsewhere, so it opens from the file system, no server.
"""

import html
import math
import os

from snake_sim.evaluation.metrics import get_key, KEYS

_STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 70em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
code { background: #f3f3f3; padding: 0 0.2em; }
img, video { max-width: 100%; display: block; margin: 0.5em 0 1.2em; }
.note { color: #555; }
"""


def _esc(x):
    return html.escape(str(x), quote=True)


def fmt(x):
    """Return a figure as short text: 234.5, 7.98, 0.416; None as '-'."""
    if x is None:
        return '-'
    if abs(x) >= 100:
        return f'{x:.1f}'
    if abs(x) >= 1:
        return f'{x:.2f}'
    return f'{x:.3f}'


def window_text(w):
    """Return a window dict as text: '5.46-15.06 s, 6 cycles'."""
    return f'{w["start_s"]:.2f}-{w["end_s"]:.2f} s, {w["cycles"]} cycles'


def learning_text(info):
    """Return the learning summary as one sentence (None without a reference)."""
    ref, last, hit = info['reference_peak_deg_s'], info['last_cycle'], info['reached']
    if ref is None or last is None:
        return None
    f = info['factor']
    if hit is None:
        head = f'{info["label"]} does not stay {f:g}x below the {info["reference_label"]} ' \
            f'peak ({ref:.1f} deg/s) in this run'
    else:
        head = f'{info["label"]} is {f:g}x below the {info["reference_label"]} peak ' \
            f'({ref:.1f} deg/s) from gait cycle {hit["cycle"]} after the ramp ' \
            f'(t = {hit["start_s"]:.2f} s) on'
    ratio = f'{last["ratio"]:.1f}x' if last['ratio'] else 'n/a'
    return (f'{head}; its last cycle ({last["start_s"]:.2f}-{last["end_s"]:.2f} s) peaks at '
            f'{last["peak_deg_s"]:.2f} deg/s, {ratio} lower')


def _page(title, body):
    return ('<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<link rel="icon" href="data:,">\n'
            f'<title>{_esc(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n'
            f'<h1>{_esc(title)}</h1>\n' + '\n'.join(body) + '\n</body>\n</html>\n')


def _video(src, caption):
    from snake_sim.evaluation.video import h264_available
    note = '' if h264_available() else (
        '<p class="note">This video is MPEG-4 Part 2 (PyAV is not installed): browsers do '
        'not play it; VLC or mpv do. <code>pip install av</code> and run again.</p>')
    return (f'<h2>{_esc(caption)}</h2>\n{note}<video controls muted preload="auto" '
            f'width="640" src="{_esc(src)}">'
            f'<a href="{_esc(src)}">{_esc(src)}</a></video>')


def _settings(report):
    gait = report['params']['gait']
    run = report['params']['run']
    sim = report['params']['sim']
    rows = [('gait', gait.get('gait')), ('head_correction', gait.get('head_correction')),
            ('omega', f'{gait["omega"]:.4g} rad/s'),
            ('alpha', f'{math.degrees(gait["alpha"]):.4g} deg'),
            ('gamma', f'{math.degrees(gait["gamma"]):.3g} deg'), ('kn', f'{gait["kn"]:g}'),
            ('n_segments', gait['n_segments']),
            ('duration', f'{run.get("duration_s", float("nan")):g} s simulated'),
            ('pipeline (gait and sim as the ROS nodes run them)', run.get('pipeline')),
            ('command rate', f'{run.get("command_rate_hz") or 0:g} Hz'),
            ('sensor profile', run.get('profile')), ('ground', sim.get('ground'))]
    out = ['<table>'] + [f'<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>' for k, v in rows]
    out.append('</table>')
    out.append('<details><summary>every parameter (report.json)</summary><pre>'
               + _esc('\n'.join(f'{k} = {v}' for part in ('gait', 'sim')
                                for k, v in report['params'][part].items()))
               + '</pre></details>')
    return out


def _bag(out_dir, rel, report):
    if 'rosbag2_mcap' not in report.get('files', {}):
        return []
    path = os.path.abspath(os.path.join(out_dir, rel))
    return ['<h2>Bag</h2>',
            f'<p>rosbag2 (MCAP): <a href="{_esc(rel)}/">{_esc(rel)}/</a>, '
            f'<code>{_esc(path)}</code>. Replay it: '
            f'<code>ros2 bag play --clock {_esc(path)}</code></p>']


def write_run_page(out_dir, report, label=''):
    """Write out_dir/index.html for one run's report (report.json's dict)."""
    files = report.get('files', {})
    w = report['window']
    body = [f'<p>Metrics over {w["cycles"]} whole steady gait cycles, '
            f'{w["start_s"]:.2f} s to {w["end_s"]:.2f} s. '
            '<a href="report.json">report.json</a></p>',
            '<table><tr><th>metric</th><th>value</th></tr>']
    body += [f'<tr><td><code>{_esc(k)}</code></td><td>{fmt(get_key(report, k))}</td></tr>'
             for k in KEYS]
    body.append('</table>')
    if 'head_camera_video' in files:
        body.append(_video(files['head_camera_video'], 'Head camera'))
    body.append('<h2>Plots</h2>')
    for key, alt in (('head_yaw_rate_plot', 'head yaw rate'), ('paths_plot', 'top view')):
        if key in files:
            body.append(f'<img src="{_esc(files[key])}" alt="{_esc(alt)}">')
    body += _bag(out_dir, files.get('rosbag2_mcap', 'bag'), report)
    body += ['<h2>Settings</h2>'] + _settings(report)
    title = f'snake-sim run: {label}' if label else 'snake-sim run'
    with open(os.path.join(out_dir, 'index.html'), 'w') as f:
        f.write(_page(title, body))


def write_compare_page(out_dir, summary, reports):
    """Write out_dir/index.html for a comparison (write_compare's summary) of reports."""
    labels = summary['runs']
    files = summary['files']
    windows = summary['windows']
    table = summary['table']
    n = windows[labels[0]]['cycles']
    body = ['<p>Runs: ' + ', '.join(
        f'<a href="../{_esc(k)}/index.html">{_esc(k)}</a> (head_correction = '
        f'{_esc(reports[k]["params"]["gait"]["head_correction"])})' for k in labels)
        + f'. Each column over the last {n} whole steady gait cycles of its run; ratio = '
        f'{_esc(labels[0])} / {_esc(labels[-1])}. <a href="report.json">report.json</a></p>',
        '<table><tr><th>metric</th>' + ''.join(f'<th>{_esc(k)}</th>' for k in labels)
        + '<th>ratio</th></tr>',
        '<tr><td>window</td>'
        + ''.join(f'<td>{_esc(window_text(windows[k]))}</td>' for k in labels)
        + '<td></td></tr>']
    for key, row in table.items():
        body.append(f'<tr><td><code>{_esc(key)}</code></td>'
                    + ''.join(f'<td>{fmt(row[k])}</td>' for k in labels)
                    + f'<td>{fmt(row["ratio"])}</td></tr>')
    body.append('</table>')
    if 'camera_side_by_side_video' in files:
        body.append(_video(files['camera_side_by_side_video'],
                           f'Head cameras: {labels[0]} left, {labels[-1]} right'))
    body.append('<h2>Learning</h2>')
    text = learning_text(summary['learning'])
    if text:
        body.append(f'<p>{_esc(text)}.</p>')
    body.append(f'<img src="{_esc(files["learning_plot"])}" alt="per-cycle peak head yaw '
                'rate">')
    body += ['<h2>Plots</h2>',
             f'<img src="{_esc(files["head_yaw_rate_plot"])}" alt="head yaw rate">',
             f'<img src="{_esc(files["paths_plot"])}" alt="top view">']
    for k in labels:
        rel = os.path.join('..', k, reports[k]['files'].get('rosbag2_mcap', 'bag'))
        part = _bag(out_dir, rel, reports[k])
        if part:
            body += [f'<h2>Bag of {_esc(k)}</h2>'] + part[1:]
    for k in labels:
        body += [f'<h2>Settings of {_esc(k)}</h2>'] + _settings(reports[k])
    with open(os.path.join(out_dir, 'index.html'), 'w') as f:
        f.write(_page('Head correction: side by side', body))
