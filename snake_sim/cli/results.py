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
snake-results: measure every head-correction mode and write docs/results.md with plots.

    snake-results                     # the full page (about 25 minutes on 2 cores)
    snake-results --quick             # the headline through the nodes and one in-process gait

Three paths, each named on the page:
- through the nodes: sim_node and gait_node as two processes on DDS loopback
  (snake_sim.evaluation.pipeline.run_nodes), in sim-owned time (lockstep: the simulation
  waits for each 50 Hz command, so figures repeat whatever the machine load) with the ideal
  sensors and with the realistic IMU/servo profile (config/profiles/realistic.yaml);
  off-grid gaits, robots of 7 and 12 segments, a 300 s run, and the same modes in real time;
- in-process: gait and simulation in one process, the gait stepped at the physics rate with
  the exact head yaw (snake_sim.evaluation.episode.run_episode), with the head camera;
- a sweep over alpha, omega and gamma (in-process) and the tuner from scratch.
Figures come from the simulator's ground truth, never from the IMU topic.
"""

import concurrent.futures
import dataclasses
import json
import math
import os
import queue
import sys
import time
import typing

import numpy as np

from snake_common.cli_support import ArgumentParser, make_dirs, number, run_main
from snake_common.resources import source_revision
from snake_gait.adaptive import load_table
from snake_sim.evaluation.episode import settle_time
from snake_sim.tuning.tune import thesis_gait

THESIS_GRID_RUNS = 545      # the thesis's three-stage grid, rerun in the measurement model
MODES = (
    ('off', {'head_correction': 'off'}),
    ('thesis (1.0, 8.28)', {'head_correction': 'fixed', 'correction_gain': 1.0,
                            'correction_phase': 8.28}),
    ('kinematic', {'head_correction': 'kinematic'}),
    ('tuned', {'head_correction': 'tuned'}),
    ('feedback', {'head_correction': 'feedback'}),
)
NODE_MODES = ('off', 'kinematic', 'tuned', 'feedback')
COMPARED = ('off', 'tuned', 'feedback')
# The issue's targets, checked on the page against what was measured (not asserted here).
TARGETS = (
    ('feedback, realistic: filtered peak', 'headline', 'realistic', 'feedback', 'peak', 30.0),
    ('feedback, realistic: RMS', 'headline', 'realistic', 'feedback', 'rms', 60.0),
    ('feedback, realistic: unfiltered peak', 'headline', 'realistic', 'feedback',
     'peak_unfiltered', 15.0),
    ('tuned, realistic: filtered peak', 'headline', 'realistic', 'tuned', 'peak', 15.0),
)
OFF_GRID = (
    ('alpha 25 deg', {'alpha': math.radians(25.0)}),
    ('alpha 35 deg', {'alpha': math.radians(35.0)}),
    ('omega 0.625 pi', {'omega': 0.625 * math.pi}),
    ('omega 1.125 pi', {'omega': 1.125 * math.pi}),
    ('gamma 5 deg', {'gait_overrides': (('gamma', math.radians(5.0)),)}),
)
LONG_S = 300.0


@dataclasses.dataclass(frozen=True)
class Case:
    """One run through the nodes: the page section, the row it belongs to, the run."""

    section: str
    row: str
    run: typing.Any     # snake_sim.evaluation.pipeline.PipelineRun


def robot_run(n_segments, mode):
    """Return the PipelineRun of the thesis-like gait (a = pi / 3, Kn = 1) on n segments."""
    from snake_sim.evaluation.pipeline import PipelineRun
    alpha = 2.0 * (math.pi / 3.0) * math.sin(math.pi / n_segments)   # 2 a sin(beta / 2)
    n = (('n_segments', n_segments),)
    return PipelineRun(mode=mode, profile='realistic', alpha=alpha, gait_overrides=n,
                       sim_overrides=n)


def node_cases(quick):
    """Return the lockstep Cases and the real-time Cases of the page."""
    from snake_sim.evaluation.pipeline import PipelineRun
    cases = [Case('headline', profile, PipelineRun(mode=mode, profile=profile))
             for profile in ('ideal', 'realistic') for mode in NODE_MODES]
    real_time = [] if quick else [
        Case('real_time', 'realistic', PipelineRun(mode=mode, profile='realistic',
                                                   clock='real_time'))
        for mode in NODE_MODES]
    if quick:
        return cases, real_time
    for row, kw in OFF_GRID:
        cases += [Case('off_grid', row, PipelineRun(mode=mode, profile='realistic', **kw))
                  for mode in COMPARED]
    for n in (7, 12):
        cases += [Case('robots', f'{n} segments', robot_run(n, mode)) for mode in COMPARED]
    cases += [Case('long', f'{LONG_S:g} s', PipelineRun(mode=mode, profile='realistic',
                                                        measure_s=LONG_S))
              for mode in COMPARED]
    # The long runs first: they set the wall time, the short ones fill in beside them.
    cases.sort(key=lambda c: -c.run.duration_s)
    return cases, real_time


def yaw_key(run):
    """Return the metrics key of the head's swing: about the turn while the gait turns."""
    gamma = dict(run.gait_overrides).get('gamma', 0.0)
    return 'head_yaw_rate_about_turn_deg_s' if gamma else 'head_yaw_rate_deg_s'


def figures(case, metrics):
    """Return the page's figures of one run through the nodes (deg/s, deg/cycle)."""
    y = metrics[yaw_key(case.run)]
    return {'section': case.section, 'row': case.row, 'mode': case.run.mode,
            'profile': case.run.profile, 'clock': case.run.clock,
            'peak': y['peak'], 'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
            'drift': metrics.get('heading_drift_deg_per_cycle'),
            'speed': metrics.get('speed_m_s'),
            'cycles': (metrics.get('window') or {}).get('cycles'),
            'per_minute': metrics.get('per_minute') or []}


def run_cases(cases, out_dir, jobs, domain_id, log):
    """
    Run cases through the nodes, jobs at a time (each pair of nodes on a domain of its own).

    Returns a list of figures() dicts in the order of cases; a run that fails gives None
    in its place and a line in the log.
    """
    from snake_sim.evaluation.pipeline import run_nodes
    domains: queue.Queue = queue.Queue()
    for k in range(jobs):
        domains.put(domain_id + k)
    t0 = time.monotonic()

    def one(index, case):
        dom = domains.get()
        try:
            where = os.path.join(out_dir, case.section, case.row.replace(' ', '_'),
                                 case.run.label)
            m = run_nodes(case.run, where, domain_id=dom)
            return figures(case, m)
        finally:
            domains.put(dom)

    results: list = [None] * len(cases)
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(one, i, c): i for i, c in enumerate(cases)}
        done = 0
        for fut in concurrent.futures.as_completed(futures):
            i = futures[fut]
            c = cases[i]
            done += 1
            try:
                results[i] = fut.result()
                f = results[i]
                log(f'[{done}/{len(cases)}] nodes {c.run.clock} {c.section} {c.row} '
                    f'{c.run.mode}: peak {f["peak"]:.2f}, unfiltered {f["peak_unfiltered"]:.2f}'
                    f', RMS {f["rms"]:.2f} deg/s ({time.monotonic() - t0:.0f} s)')
            except (RuntimeError, OSError, ValueError, KeyError) as e:
                log(f'[{done}/{len(cases)}] nodes {c.section} {c.row} {c.run.mode}: FAILED: {e}')
    return results


def with_ratios(rows):
    """Add x_peak, x_peak_unfiltered, x_rms: off's figure over this one, same section/row."""
    off = {(r['section'], r['row'], r['clock']): r for r in rows
           if r is not None and r['mode'] == 'off'}
    for r in rows:
        if r is None:
            continue
        base = off.get((r['section'], r['row'], r['clock']))
        for k in ('peak', 'peak_unfiltered', 'rms'):
            r[f'x_{k}'] = base[k] / r[k] if base is not None and r[k] else None
    return rows


def runs_needed(label, table, alpha, omega):
    """Return the simulation runs a mode needed to find its (g, h), as text."""
    if label.startswith('thesis'):
        return f'{THESIS_GRID_RUNS} (thesis grid)'
    if label in ('off', 'kinematic'):
        return '0'
    i = int(np.argmin(np.abs(np.asarray(table.alpha) - alpha)))
    j = int(np.argmin(np.abs(np.asarray(table.omega) - abs(omega))))
    runs = table.meta.get('runs')
    third = table.meta.get('third_runs')
    text = f'{runs[i][j]} (g, h)' if runs else '?'
    if third:
        text += f' + {third[i][j]} (third harmonic)'
    return text if label == 'tuned' else text + ' + 0 (feedback)'


def run_mode(extra, omega, cycles, camera, gamma=0.0, alpha=None):
    """Run one in-process episode of the thesis gait (camera: the thesis's cubes ahead)."""
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.physics.params import SimParams
    gait = thesis_gait(omega, gamma=gamma, **extra)
    if alpha is not None:
        gait = dataclasses.replace(gait, alpha=alpha)
    objects = ('cubes',) if camera else ()
    sim = SimParams(n_segments=9, objects=objects)
    duration = settle_time(gait) + cycles * 2 * math.pi / abs(omega) + 0.5
    return run_episode(gait, sim, duration_s=duration, camera=camera)


def fmt(x, digits=2):
    """Return x with digits decimals, '-' for None."""
    return '-' if x is None else f'{x:.{digits}f}'


def main(argv=None):
    """Run snake-results; returns 0, 2 for a bad argument, 1 if a run or the output fails."""
    return run_main('snake-results', _main, argv)


def _log(text):
    sys.stdout.write(text + '\n')
    sys.stdout.flush()


def _main(argv):
    ap = ArgumentParser(prog='snake-results', description=__doc__.split('\n')[1])
    ap.add_argument('--out', default='docs', help='folder for results.md and results/ plots')
    ap.add_argument('--cycles', type=number(1.0, 50.0), default=6.0,
                    help='steady cycles per in-process run (1 .. 50)')
    ap.add_argument('--quick', action='store_true',
                    help='the headline through the nodes and 1.25 pi in-process only')
    ap.add_argument('--no-sweep', action='store_true', help='skip the alpha/omega/gamma sweep')
    ap.add_argument('--no-nodes', action='store_true', help='skip the runs through the nodes')
    ap.add_argument('--jobs', type=number(1, 8, kind=int), default=2,
                    help='node pairs run at once in sim-owned time (1 .. 8; default 2)')
    ap.add_argument('--domain-id', type=number(1, 200, kind=int),
                    default=int(os.environ.get('ROS_DOMAIN_ID', '70')) % 200 or 70,
                    help='first ROS_DOMAIN_ID of the node runs (jobs use consecutive ids)')
    args = ap.parse_args(argv)
    make_dirs(args.out)   # before minutes of simulation, not after
    plots = os.path.join(args.out, 'results')
    make_dirs(plots)
    table = load_table('')
    t0 = time.perf_counter()
    data: dict = {'table': {k: table.meta.get(k) for k in ('date', 'total_runs')},
                  'revision': source_revision()}
    data['table']['git_revision'] = table_revision(table.meta)

    failed = 0                # runs through the nodes that failed
    if not args.no_nodes:
        missing = _node_modules_missing()
        if missing:
            sys.stderr.write(
                f'snake-results: error: the runs through the nodes need {missing}, which '
                f'{sys.executable} does not have: run `make results` (it sets up .venv with '
                'real rclpy and the messages, as make test does), or pass --no-nodes\n')
            return 1
        cases, real_time = node_cases(args.quick)
        runs_dir = os.path.join(plots, 'nodes')
        _log(f'through the nodes: {len(cases)} runs in sim-owned time, {args.jobs} at once, '
             f'then {len(real_time)} in real time one at a time')
        rows = run_cases(cases, runs_dir, args.jobs, args.domain_id, _log)
        # Real time is load-sensitive: nothing else runs beside it.
        rows += run_cases(real_time, runs_dir, 1, args.domain_id, _log)
        data['nodes'] = with_ratios(rows)
        failed = sum(r is None for r in rows)

    in_process = in_process_section(args, table, plots, t0)
    data.update(in_process)
    data['wall_time_s'] = time.perf_counter() - t0
    with open(os.path.join(plots, 'results.json'), 'w') as f:
        json.dump(data, f, indent=2)
    write_markdown(os.path.join(args.out, 'results.md'), table, data)
    _log(f'wrote {os.path.join(args.out, "results.md")} ({data["wall_time_s"]:.0f} s)')
    if failed:
        # The page leaves out what failed: said, and the command fails.
        sys.stderr.write(f'snake-results: {failed} of {len(rows)} runs through the nodes '
                         'failed, and results.md leaves them out (the logs of their nodes are '
                         f'under {runs_dir})\n')
        return 1
    return 0


def _node_modules_missing():
    """Return the modules the node runs need that cannot be imported here, as text ('': none)."""
    import importlib.util
    missing = [m for m in ('rclpy', 'diagnostic_msgs', 'sensor_msgs', 'rosgraph_msgs')
               if importlib.util.find_spec(m) is None]
    return ', '.join(missing)


def in_process_section(args, table, plots, t0):
    """Run the in-process comparison (with the camera), the sweep and the tuner from scratch."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from snake_sim.evaluation.metrics import lowpass

    omegas = (1.25 * math.pi,) if args.quick else (1.25 * math.pi, 0.5 * math.pi)
    data: dict = {'in_process': []}
    for omega in omegas:
        results = {}
        for label, extra in MODES:
            res = run_mode(extra, omega, args.cycles, camera=True)
            results[label] = res
            _log(f'in-process omega {omega:.3f}: {label}: peak '
                 f'{res.metrics["head_yaw_rate_deg_s"]["peak"]:.2f} deg/s '
                 f'({time.perf_counter() - t0:.0f} s)')
        off = results['off'].metrics['head_yaw_rate_deg_s']
        for label, res in results.items():
            m = res.metrics
            y = m['head_yaw_rate_deg_s']
            cam = m['camera_shift_px_per_frame']
            data['in_process'].append({
                'omega': omega, 'mode': label, 'peak': y['peak'],
                'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
                'x_peak': off['peak'] / y['peak'],
                'x_peak_unfiltered': off['peak_unfiltered'] / y['peak_unfiltered'],
                'x_rms': off['rms'] / y['rms'],
                'speed': m['speed_m_s'], 'bl': m['body_lengths_per_cycle'],
                'drift': m['heading_drift_deg_per_cycle'],
                'cam_rms': cam['rms'], 'cam_peak': cam['peak'],
                'cam_rejected': cam.get('rejected_frames'),
                'cam_frames': len(res.frames or ()),
                'runs': runs_needed(label, table, thesis_gait(omega).alpha, omega)})
        key = f'{omega / math.pi:g}pi'
        fig, ax = plt.subplots(figsize=(9, 4))
        for label, res in results.items():
            s = res.series
            w = res.metrics['window']
            sel = (s['t'] >= w['start_s']) & (s['t'] <= w['end_s'])
            rate = np.degrees(lowpass(s['head_yaw_rate'], res.sim_params.physics_rate_hz))
            ax.plot(s['t'][sel], rate[sel], lw=1.0, label=label)
        ax.set_xlabel('time (s)')
        ax.set_ylabel('head yaw rate (deg/s)')
        ax.set_title(f'Head yaw rate, thesis gait, omega = {omega / math.pi:g} pi rad/s '
                     '(in-process)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc='upper right')
        fig.tight_layout()
        fig.savefig(os.path.join(plots, f'yaw_rate_{key}.png'), dpi=110)
        ax.set_ylim(-20, 20)
        fig.savefig(os.path.join(plots, f'yaw_rate_{key}_zoom.png'), dpi=110)
        plt.close(fig)
    data['omegas'] = list(omegas)

    sweep = []
    if not (args.quick or args.no_sweep):
        for alpha_deg in (20.0, 30.0, 45.0):
            for omega in (0.5 * math.pi, math.pi, 1.5 * math.pi):
                for gamma_deg in (-10.0, 0.0, 10.0):
                    alpha, gamma = math.radians(alpha_deg), math.radians(gamma_deg)
                    peaks = {}
                    for mode in COMPARED:
                        res = run_mode({'head_correction': mode}, omega, 4.0, False, gamma,
                                       alpha)
                        peaks[mode] = res.metrics['head_yaw_rate_about_turn_deg_s']['peak']
                    po, pt, pf = peaks['off'], peaks['tuned'], peaks['feedback']
                    sweep.append({'alpha_deg': alpha_deg, 'omega': omega,
                                  'gamma_deg': gamma_deg, 'off_peak': po, 'tuned_peak': pt,
                                  'ratio': po / pt, 'feedback_peak': pf,
                                  'feedback_ratio': po / pf})
                    _log(f'sweep alpha {alpha_deg:g} omega {omega:.2f} gamma {gamma_deg:+g}: '
                         f'{po:.1f} -> tuned {pt:.2f} ({po / pt:.1f}x), feedback {pf:.2f} '
                         f'deg/s ({po / pf:.1f}x)')
    data['sweep'] = sweep
    if not args.quick:
        # The tuner from scratch: Nelder-Mead from the kinematic seed on the thesis gait.
        from snake_sim.tuning.tune import pybullet_evaluator, tune_gh
        gait = thesis_gait(1.25 * math.pi)
        t1 = time.perf_counter()
        res = tune_gh(pybullet_evaluator(gait), gait.beta_rad, max_runs=60)
        off_peak = data['in_process'][0]['peak']
        data['from_scratch'] = {'g': res.g, 'h': res.h, 'runs': res.runs,
                                'peak': res.metrics['peak'], 'rms': res.metrics['rms'],
                                'peak_x': off_peak / res.metrics['peak'],
                                'wall_time_s': time.perf_counter() - t1}
        _log(f'from scratch: (g, h) = ({res.g:.4f}, {res.h:.4f}) in {res.runs} runs, peak '
             f'{res.metrics["peak"]:.2f} deg/s')
    return data


def _node_rows(data, section, row=None):
    return [r for r in data.get('nodes', ()) if r is not None and r['section'] == section
            and (row is None or r['row'] == row)]


def _find(data, section, row, mode):
    for r in _node_rows(data, section, row):
        if r['mode'] == mode:
            return r
    return None


def markdown_nodes(data):
    """Return the page's lines for the runs through the nodes."""
    if 'nodes' not in data:
        return []
    lines = ['## Through the nodes', '',
             'sim_node and gait_node as two processes on DDS loopback '
             '(`snake_sim.evaluation.pipeline`, '
             '`bench/pipeline.py`), gait_node at 50 Hz, thesis gait (alpha 41.04 deg, omega '
             '1.25 pi rad/s), 20 s warm-up then 12 s measured, flat ground; figures from '
             "sim_node's ground truth (report.json), not from the IMU topic. Sim-owned time "
             '(lockstep) unless a section says otherwise. Profiles: ideal = exact IMU at 100 Hz '
             'with no delay, ideal servo (a position motor); realistic = IMU at 100 Hz, 30 ms '
             'late, gyro noise 0.01 rad/s per sample, gyro bias 0.02 rad/s, a 42 Hz gyro '
             'filter (the MPU-6050 DLPF), no orientation, and the Hiwonder LX-16A bus servo '
             'model (0.24 deg resolution and deadband, 0.5 deg backlash, 6.5 rad/s no-load: '
             'snake_sim.physics.servo_model, '
             '[hardware.md](hardware.md)) (config/profiles/realistic.yaml). x = off / this, in '
             'the same path and profile. '
             "Lockstep is the simulation's ideal command path (each command followed from its "
             "stamp, no servo frames); the robot's path (the driver's chain, a board, hobby "
             'servos) is measured in [robot_path.md](robot_path.md).',
             '']
    head = ('| mode | peak deg/s (10 Hz) | x | peak unfiltered | x | RMS deg/s | x | '
            'heading drift deg/cycle |')
    rule = '|---|---|---|---|---|---|---|---|'
    for profile in ('ideal', 'realistic'):
        rows = _node_rows(data, 'headline', profile)
        if not rows:
            continue
        lines += [f'### {profile} sensors', '', head, rule]
        for r in rows:
            lines.append(f'| {r["mode"]} | {fmt(r["peak"])} | {fmt(r["x_peak"], 1)} | '
                         f'{fmt(r["peak_unfiltered"])} | {fmt(r["x_peak_unfiltered"], 1)} | '
                         f'{fmt(r["rms"])} | {fmt(r["x_rms"], 1)} | {fmt(r["drift"])} |')
        lines.append('')
    checks = []
    for text, section, row, mode, key, target in TARGETS:
        r = _find(data, section, row, mode)
        x = None if r is None else r.get(f'x_{key}')
        verdict = '-' if x is None else ('met' if x >= target else 'NOT met')
        checks.append(f'| {text} | >= {target:g}x | {fmt(x, 1)}x | {verdict} |')
    for section, title in (('off_grid', 'off-grid gait'), ('robots', 'robot')):
        for row in dict.fromkeys(r['row'] for r in _node_rows(data, section)):
            for mode in ('tuned', 'feedback'):
                r = _find(data, section, row, mode)
                x = None if r is None else r.get('x_peak')
                verdict = '-' if x is None else ('met' if x >= 10.0 else 'NOT met')
                checks.append(f'| {mode}, {title} {row}: filtered peak | >= 10x | '
                              f'{fmt(x, 1)}x | {verdict} |')
    lines += ['### Against the targets', '',
              "Computed from the runs on this page (issue 9's targets).", '',
              '| target | wanted | measured | |', '|---|---|---|---|'] + checks + ['']
    for section, title, note in (
            ('off_grid', 'Gaits that are not nodes of the tuned table',
             'Realistic profile. One input changed at a time from the thesis gait; with gamma '
             '5 deg the head has to turn with the body, so the figure is the yaw rate about '
             'the mean turn (`head_yaw_rate_about_turn_deg_s`).'),
            ('robots', 'Other robots',
             'Realistic profile, a = pi/3 winding, Kn = 1 (alpha = 2 a sin(pi / n)), omega '
             '1.25 pi; tuned and feedback use the packaged table for that robot '
             '(config/head_correction_tables/, made by `snake-tune --table --n-segments N`).')):
        rows_by: dict = {}
        for r in _node_rows(data, section):
            rows_by.setdefault(r['row'], {})[r['mode']] = r
        if not rows_by:
            continue
        lines += [f'### {title}', '', note, '',
                  '| case | off deg/s | tuned deg/s | x | unfiltered x | feedback deg/s | x | '
                  'unfiltered x | RMS x (feedback) |', '|---|---|---|---|---|---|---|---|---|']
        for row, by in rows_by.items():
            o, t, f = (by.get(m) or {} for m in COMPARED)
            lines.append(f'| {row} | {fmt(o.get("peak"), 1)} | {fmt(t.get("peak"))} | '
                         f'{fmt(t.get("x_peak"), 1)} | {fmt(t.get("x_peak_unfiltered"), 1)} | '
                         f'{fmt(f.get("peak"))} | {fmt(f.get("x_peak"), 1)} | '
                         f'{fmt(f.get("x_peak_unfiltered"), 1)} | {fmt(f.get("x_rms"), 1)} |')
        lines.append('')
    long_rows = _node_rows(data, 'long')
    if long_rows:
        lines += [f'### {LONG_S:g} s straight', '',
                  'Realistic profile, thesis gait, 20 s warm-up then '
                  f'{LONG_S:g} s measured, minute by minute (10 Hz filtered peak).', '',
                  '| mode | first minute deg/s | last minute deg/s | change | heading drift '
                  'deg/cycle (whole run) | per minute |', '|---|---|---|---|---|---|']
        for r in long_rows:
            pm = r['per_minute']
            if not pm:
                continue
            first, last = pm[0]['peak'], pm[-1]['peak']
            change = (last - first) / first * 100.0 if first else None
            lines.append(f'| {r["mode"]} | {fmt(first)} | {fmt(last)} | '
                         f'{fmt(change, 1)} % | {fmt(r["drift"])} | '
                         + ', '.join(fmt(m['peak'], 1) for m in pm) + ' |')
        lines.append('')
    rt = _node_rows(data, 'real_time')
    if rt:
        lines += ['### Real time', '',
                  'The same two processes on the wall clock, as on the robot (realistic '
                  "profile), one run at a time: these figures depend on the machine's load "
                  'at the time; the lockstep column is the sim-owned figure above.', '',
                  '| mode | peak deg/s | x | lockstep x | real time / lockstep | RMS x |',
                  '|---|---|---|---|---|---|']
        for r in rt:
            lock = _find(data, 'headline', 'realistic', r['mode'])
            lx = None if lock is None else lock.get('x_peak')
            rel = r['x_peak'] / lx if (lx and r.get('x_peak')) else None
            lines.append(f'| {r["mode"]} | {fmt(r["peak"])} | {fmt(r["x_peak"], 1)} | '
                         f'{fmt(lx, 1)} | {fmt(rel, 2)} | {fmt(r["x_rms"], 1)} |')
        lines.append('')
    return lines


def table_revision(meta):
    """
    Return the revision a table's (g, h) were tuned at: its own, or its 'gh' provenance's.

    snake-tune records the revision per step (provenance: gh, third, turn, evaluate); None
    when the table records none.
    """
    prov = meta.get('provenance') or {}
    for key in ('gh', *prov):
        rev = (prov.get(key) or {}).get('git_revision') if isinstance(prov, dict) else None
        if rev:
            return rev
    return meta.get('git_revision')


ROS2_CONTROL_FIGURES = 'ros2_control_path.json'   # in OUT/results/, from the bench


def markdown_ros2_control(summary):
    """
    Return the page's lines for the runs through controller_manager, [] without a summary.

    summary: what bench/ros2_control_path.py --json wrote (it needs the bench's Jazzy with
    ros2_control, so make results renders the committed figures and does not re-run them).
    Each cell is the median peak of the bench's rounds; x is off / mode in the same path,
    and "of direct" is that x against the direct path's.
    """
    rows = (summary or {}).get('rows') or []
    if not rows:
        return []
    cells: dict = {}
    for r in rows:
        cells.setdefault((r['path'], r['mode']), []).append(r)

    def median(key):
        runs = sorted(cells[key], key=lambda r: r['peak_deg_s'])
        return runs[len(runs) // 2]

    def ms(q, scale):
        return f'{scale * q["median"]:.1f} / {scale * q["p95"]:.1f}' if q else ''
    paths = list(dict.fromkeys(r['path'] for r in rows))
    modes = list(dict.fromkeys(r['mode'] for r in rows))
    n = summary.get('repeats', 1)
    load = summary.get('load_average') or []
    lines = ['## Through controller_manager (ros2_control)', '',
             f'Measured by `bench/ros2_control_path.py` on {summary.get("date", "?")} at '
             f'revision {summary.get("revision") or "?"} ({summary.get("machine_cpus", "?")} '
             f'cores, load average {load[0] if load else "?"} at the start, other jobs beside '
             'it); `make results` does not re-run it (it needs the Jazzy bench with '
             'ros2_control) and renders the committed figures, docs/results/'
             f'{ROS2_CONTROL_FIGURES}. sim.launch.py in real time as separate processes, every '
             f'node on the {summary.get("clock", "system")} clock, thesis gait, '
             f'{summary.get("warmup_s", 20):g} s warm-up then {summary.get("measure_s", 12):g} '
             "s measured, realistic defaults of sim.yaml, flat scene; the head's yaw rate from "
             "sim_node's report (the simulation's ground truth: the robot has no such sensor). "
             "direct: gait_node's joint_commands to sim_node; trajectory (the default with "
             "ros2_control:=true) and forward: gait_node -> the stream's controllers -> "
             'TopicBasedSystem -> sim_node, controller_manager at 100 Hz. Each cell is the run '
             f'of median peak of {n} round{"s" if n != 1 else ""}; delay and error: every '
             "command the hardware sent against the gait's target for its stamp (median / 95th "
             'percentile). [ros2_control.md](ros2_control.md#measured) explains the figures.',
             '',
             '| path | mode | peak deg/s (10 Hz) | runs | x off | of the direct x | speed m/s | '
             'speed vs direct | delay ms | error mrad |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for path in paths:
        for mode in modes:
            if (path, mode) not in cells:
                continue
            r = median((path, mode))
            peaks = sorted(c['peak_deg_s'] for c in cells[(path, mode)])
            spread = (f'{peaks[0]:.2f} - {peaks[-1]:.2f}' if len(peaks) > 1 else '')
            x = of_direct = vs_direct = ''
            if (path, 'off') in cells and r['peak_deg_s']:
                xv = median((path, 'off'))['peak_deg_s'] / r['peak_deg_s']
                x = f'{xv:.1f}'
                if path != 'direct' and ('direct', mode) in cells and \
                        ('direct', 'off') in cells:
                    dx = (median(('direct', 'off'))['peak_deg_s'] /
                          median(('direct', mode))['peak_deg_s'])
                    of_direct = f'{100 * xv / dx:.0f} %' if mode != 'off' else ''
            if path != 'direct' and ('direct', mode) in cells:
                dv = r['speed_m_s'] / median(('direct', mode))['speed_m_s'] - 1.0
                vs_direct = f'{100 * dv:+.1f} %'
            lines.append(f'| {path} | {mode} | {r["peak_deg_s"]:.2f} | {spread} | {x} | '
                         f'{of_direct} | {r["speed_m_s"]:.4f} | {vs_direct} | '
                         f'{ms(r.get("delay_s"), 1e3)} | {ms(r.get("error_rad"), 1e3)} |')
    return lines + ['']


def write_markdown(path, table, data):
    """Write docs/results.md from the data snake-results measured."""
    meta = data['table']
    lines = [
        '# Head correction results',
        '',
        'Generated by `snake-results` (`make results`); do not edit by hand. Head yaw rate of '
        'the PyBullet model of docs/simulation.md (wheels ground). Metrics over whole steady '
        'gait cycles; "peak" is after a 10 Hz zero-phase low-pass, "unfiltered" is the raw '
        'peak, RMS is of the filtered rate. The tuned and feedback modes use the packaged '
        f'table (config/head_correction_table.yaml, {meta.get("total_runs", "?")} runs, '
        f'tuned {meta.get("date", "?")} at revision {meta.get("git_revision") or "?"}). '
        f'This page: revision {data.get("revision") or "unknown (not run from a git clone)"}.',
        '',
    ]
    lines += markdown_nodes(data)
    figures = os.path.join(os.path.dirname(path), 'results', ROS2_CONTROL_FIGURES)
    if os.path.exists(figures):
        with open(figures) as f:
            lines += markdown_ros2_control(json.load(f))
    lines += ['## In-process', '',
              'Gait and simulation in one process, the gait stepped at the physics rate (240 '
              'Hz) with the exact head yaw: the model the table was tuned in, not the path '
              "users run. Thesis gait, the thesis's row of six cubes ahead, head camera "
              '160x120 at 30 fps (frame-to-frame shift by phase correlation; frames whose '
              'correlation is too weak to trust are rejected and counted).', '']
    for omega in data['omegas']:
        lines += [f'### omega = {omega / math.pi:g} pi rad/s', '',
                  '| mode | peak deg/s | x | unfiltered | x | RMS deg/s | x | speed m/s | '
                  'body lengths/cycle | heading drift deg/cycle | camera px/frame RMS / peak '
                  '| rejected frames | runs to find (g, h) |',
                  '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
        for r in data['in_process']:
            if r['omega'] != omega:
                continue
            lines.append(
                f'| {r["mode"]} | {fmt(r["peak"])} | {fmt(r["x_peak"], 1)} | '
                f'{fmt(r["peak_unfiltered"])} | {fmt(r["x_peak_unfiltered"], 1)} | '
                f'{fmt(r["rms"])} | {fmt(r["x_rms"], 1)} | {fmt(r["speed"], 3)} | '
                f'{fmt(r["bl"], 3)} | {fmt(r["drift"], 2)} | {fmt(r["cam_rms"])} / '
                f'{fmt(r["cam_peak"])} | {r["cam_rejected"]} of {r["cam_frames"]} | '
                f'{r["runs"]} |')
        key = f'{omega / math.pi:g}pi'
        lines += ['', f'![head yaw rate](results/yaw_rate_{key}.png)',
                  f'![head yaw rate, zoomed](results/yaw_rate_{key}_zoom.png)', '']
    scratch = data.get('from_scratch')
    if scratch:
        lines += ['## Tuning from scratch', '',
                  'snake-tune on the thesis gait at omega = 1.25 pi (in-process), Nelder-Mead '
                  f'from the kinematic seed (1, 8.5): (g, h) = ({scratch["g"]:.4f}, '
                  f'{scratch["h"]:.4f}) in {scratch["runs"]} runs '
                  f'({scratch["wall_time_s"]:.0f} s), peak {scratch["peak"]:.2f} deg/s, '
                  f'{scratch["peak_x"]:.1f}x lower than off (RMS {scratch["rms"]:.2f} deg/s). '
                  'The thesis needed 545 runs of a grid for (1.0, 8.28).', '']
    sweep = data.get('sweep')
    if sweep:
        worst = min(sweep, key=lambda s: s['ratio'])
        worst_fb = min(sweep, key=lambda s: s['feedback_ratio'])
        lines += ['## Across gaits (in-process)', '',
                  'Peak head yaw rate about the turn, over alpha, omega and gamma (4 steady '
                  'cycles each, no camera, exact IMU). While the snake turns its head has to '
                  'turn with it, so the figure is the yaw rate minus its mean over the window.',
                  '',
                  '| alpha deg | omega rad/s | gamma deg | off deg/s | tuned deg/s | x | '
                  'feedback deg/s | x |',
                  '|---|---|---|---|---|---|---|---|']
        for s in sweep:
            lines.append(f'| {s["alpha_deg"]:g} | {s["omega"]:.3f} | {s["gamma_deg"]:+g} | '
                         f'{s["off_peak"]:.1f} | {s["tuned_peak"]:.2f} | {s["ratio"]:.1f} | '
                         f'{s["feedback_peak"]:.2f} | {s["feedback_ratio"]:.1f} |')
        lines += ['', f'Smallest reduction, tuned: {worst["ratio"]:.1f}x (alpha '
                  f'{worst["alpha_deg"]:g} deg, omega {worst["omega"]:.3f} rad/s, gamma '
                  f'{worst["gamma_deg"]:+g} deg); feedback: {worst_fb["feedback_ratio"]:.1f}x '
                  f'(alpha {worst_fb["alpha_deg"]:g} deg, omega {worst_fb["omega"]:.3f} rad/s, '
                  f'gamma {worst_fb["gamma_deg"]:+g} deg).', '']
    lines += [f'Wall time for this page: {data["wall_time_s"]:.0f} s.', '']
    with open(path, 'w') as f:
        f.write('\n'.join(lines))


if __name__ == '__main__':
    sys.exit(main())
