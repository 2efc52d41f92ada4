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
The head correction through the robot's actuation chain, in process, at ten frame phases.

    .venv/bin/python bench/robot_path.py [--boards ssc32,lx16a,lsc] [--phases 10]
        [--modes off,tuned,feedback] [--warmup-s 20] [--measure-s 8] [--jobs 2]
        [--steps] [--wire [--only-wire]] [--out bench_out/robot_path]

Path: the in-process pipeline (gait loop at 50 Hz, the realistic head IMU) with the
command path of the robot: the driver's ActuationChain and ServoLink (frames at the
board's cadence, the time each frame acts, quantisation, calibration limits) against the
board model (snake_driver.boards: line time at the baud rate, the board's interpolation and
pulse period), and the servo model of that board's servo class (snake_sim.physics.
servo_model: deadband, resolution, backlash, loop lag, torque-speed line). Boards:
ssc32 (115200 baud, HS-422 analogue servos), lx16a (115200, LX-16A bus servos), lsc (9600,
HS-422), maestro (115200, HS-5645MG digital servos). The frame phase (when the link
connects, against the gait's ticks) is swept over one frame period; off runs at phase 0.

What only the simulation has here: sim time (the link is driven on the simulation's clock,
not a thread), a set frame phase, and ground truth for the figures. --wire measures the
robot's own path: gait_node, driver_node and sim_node as separate processes in real time,
the driver's bytes on a pty to sim_node's board model (what hil.launch.py runs).

Prints, per board and mode: the filtered peak, unfiltered peak and RMS head yaw rate
(deg/s) at the worst, median and best phase, and the ratios against off on the same path.
--steps adds, per board, a 60 s run with omega stepped 1.25 pi -> pi at 20 s and alpha
41 -> 30 deg at 40 s: the per-cycle peak from the first cycle and the time to 10x after
full amplitude and after each step. Asserts nothing.
"""

import argparse
import concurrent.futures
import json
import math
import os
import sys
import time

import numpy as np

BOARDS = {'ssc32': (115200, 'hs422'), 'lx16a': (115200, 'lx16a'), 'lsc': (9600, 'hs422'),
          'maestro': (115200, 'hs5645mg')}
STEP_OMEGA = (1.25 * math.pi, math.pi)
STEP_ALPHA = (math.radians(41.04), math.radians(30.0))


def _overrides(board, phase_s):
    baud, servo = BOARDS[board]
    return (('actuation', board), ('actuation_phase_s', float(phase_s)),
            ('actuation_baud', baud), ('servo_profile', servo))


def _one(job):
    from snake_sim.evaluation.pipeline import PipelineRun, run_in_process
    board, mode, phase_s, warmup_s, measure_s = job
    run = PipelineRun(mode=mode, profile='realistic', warmup_s=warmup_s, measure_s=measure_s,
                      sim_overrides=_overrides(board, phase_s))
    t0 = time.perf_counter()
    m = run_in_process(run)
    y = m['head_yaw_rate_deg_s']
    return {'board': board, 'mode': mode, 'phase_s': phase_s, 'peak': y['peak'],
            'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
            'speed_m_s': m['speed_m_s'], 'wall_s': time.perf_counter() - t0}


def _wire(job):
    from snake_sim.evaluation.pipeline import PipelineRun, run_nodes
    board, mode, warmup_s, measure_s, out, domain = job
    baud, servo = BOARDS[board]
    run = PipelineRun(mode=mode, profile='realistic', clock='real_time', warmup_s=warmup_s,
                      measure_s=measure_s, wire=board, wire_baud=baud,
                      sim_overrides=(('servo_profile', servo),))
    t0 = time.perf_counter()
    rep = run_nodes(run, os.path.join(out, 'wire', f'{board}-{mode}'), domain_id=domain)
    y = rep['head_yaw_rate_deg_s']
    return {'board': board, 'mode': mode, 'path': 'wire', 'peak': y['peak'],
            'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
            'speed_m_s': rep['speed_m_s'], 'real_time_factor': rep['real_time_factor'],
            'wall_s': time.perf_counter() - t0}


def per_cycle_peaks(series, rate_hz):
    """Return [(cycle start s, peak |10 Hz low-passed head yaw rate| deg/s)] per gait cycle."""
    from snake_sim.evaluation.metrics import lowpass
    yr = np.degrees(np.abs(lowpass(np.asarray(series['head_yaw_rate']), rate_hz)))
    ph = np.asarray(series['phase'], dtype=float)
    t = np.asarray(series['t'], dtype=float)
    out = []
    ok = np.isfinite(ph)
    if not ok.any():
        return out
    k = np.floor(np.where(ok, ph, -1.0) / (2.0 * math.pi))
    for c in range(1, int(np.nanmax(k))):
        sel = ok & (k == c)
        if sel.sum() > 10:
            out.append((float(t[sel][0]), float(yr[sel].max())))
    return out


def _steps(job):
    from snake_gait.generator import GaitGenerator
    from snake_sim.evaluation.episode import run_episode
    from snake_sim.evaluation.pipeline import PipelineRun
    board, mode = job
    run = PipelineRun(mode=mode, profile='realistic', warmup_s=0.0, measure_s=60.0,
                      sim_overrides=_overrides(board, 0.0))
    sp = run.sim_params()
    gp = run.gait_params()
    gen = GaitGenerator(gp)
    state = {'stage': 0}

    def on_step(sim, out, g):
        if state['stage'] == 0 and sim.time_s >= 20.0:
            g.command(omega=STEP_OMEGA[1])
            state['stage'] = 1
        elif state['stage'] == 1 and sim.time_s >= 40.0:
            g.command(alpha=STEP_ALPHA[1])
            state['stage'] = 2
        return False

    node = dict(run.sim_overrides)
    res = run_episode(gp, sp, 60.0, pipeline=True, generator=gen, on_step=on_step,
                      actuation=node['actuation'], actuation_phase_s=0.0,
                      actuation_baud=node['actuation_baud'],
                      metrics_fn=lambda s, f, ft: {})
    alpha = np.asarray(res.series['alpha'], dtype=float)
    t = np.asarray(res.series['t'], dtype=float)
    full = t[np.argmax(alpha >= 0.999 * gp.alpha)] if np.any(alpha >= 0.999 * gp.alpha) \
        else math.nan
    return {'board': board, 'mode': mode, 'full_amplitude_s': float(full),
            'cycles': per_cycle_peaks(res.series, sp.physics_rate_hz)}


def time_to_ratio(corrected, off, start_s, end_s, ratio=10.0):
    """Return s after start_s until a cycle's peak is ratio x below off's (None: never)."""
    ref = [p for t, p in off if start_s <= t < end_s]
    if not ref:
        return None
    level = float(np.median(ref)) / ratio
    for t, p in corrected:
        if start_s <= t < end_s and p <= level:
            return t - start_s
    return None


def _pool(jobs, fn, n):
    if n <= 1:
        return [fn(j) for j in jobs]
    with concurrent.futures.ProcessPoolExecutor(n) as ex:
        return list(ex.map(fn, jobs))


def main(argv=None):
    """Run the sweep; print the table; write OUT/robot_path.json."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--boards', default='ssc32,lx16a,lsc')
    ap.add_argument('--phases', type=int, default=10)
    ap.add_argument('--modes', default='off,tuned,feedback')
    ap.add_argument('--warmup-s', type=float, default=20.0)
    ap.add_argument('--measure-s', type=float, default=8.0)
    ap.add_argument('--jobs', type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument('--steps', action='store_true')
    ap.add_argument('--wire', action='store_true',
                    help='also through the wire: gait_node, driver_node and sim_node as '
                    'processes, a pty, real time (one run per board and mode)')
    ap.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 57)))
    ap.add_argument('--only-wire', action='store_true', help='skip the in-process sweep')
    ap.add_argument('--out', default='bench_out/robot_path')
    a = ap.parse_args(argv)
    boards = [b for b in a.boards.split(',') if b]
    modes = [m for m in a.modes.split(',') if m]
    from snake_driver.link import frame_budget
    from snake_driver.protocols import make_protocol
    jobs = []
    for b in boards:
        proto = make_protocol(b)
        period = frame_budget(proto, list(range(16)), 50.0, BOARDS[b][0])[0]
        for m in modes:
            phases = [0.0] if m == 'off' else [period * k / a.phases for k in range(a.phases)]
            jobs += [(b, m, ph, a.warmup_s, a.measure_s) for ph in phases]
    t0 = time.perf_counter()
    rows = [] if a.only_wire else _pool(jobs, _one, a.jobs)
    print(f'# bench/robot_path.py: {len(rows)} runs in {time.perf_counter() - t0:.0f} s '
          "(in process, the robot's chain, link and board model, realistic IMU; "
          f'{a.warmup_s:g} s warm-up, {a.measure_s:g} s measured)')
    print('| board | servo | mode | filtered peak worst / median / best | unfiltered worst | '
          'RMS worst | ratio peak (worst) | ratio unfiltered (worst) | ratio RMS (worst) |')
    print('|---|---|---|---|---|---|---|---|---|')
    table = []
    for b in boards:
        off = [r for r in rows if r['board'] == b and r['mode'] == 'off']
        for m in modes:
            rs = [r for r in rows if r['board'] == b and r['mode'] == m]
            if not rs:
                continue
            pk = sorted(r['peak'] for r in rs)
            unf = max(r['peak_unfiltered'] for r in rs)
            rms = max(r['rms'] for r in rs)
            entry = {'board': b, 'baud': BOARDS[b][0], 'servo': BOARDS[b][1], 'mode': m,
                     'peak_worst': pk[-1], 'peak_median': float(np.median(pk)),
                     'peak_best': pk[0], 'unfiltered_worst': unf, 'rms_worst': rms,
                     'phases': len(rs)}
            if off:
                o = off[0]
                entry.update(ratio_peak=o['peak'] / pk[-1],
                             ratio_unfiltered=o['peak_unfiltered'] / unf,
                             ratio_rms=o['rms'] / rms)
            table.append(entry)
            r = (f"{entry.get('ratio_peak', math.nan):.1f}x",
                 f"{entry.get('ratio_unfiltered', math.nan):.1f}x",
                 f"{entry.get('ratio_rms', math.nan):.1f}x")
            print(f'| {b} {BOARDS[b][0]} | {BOARDS[b][1]} | {m} | {pk[-1]:.1f} / '
                  f'{np.median(pk):.1f} / {pk[0]:.1f} | {unf:.1f} | {rms:.1f} | '
                  f'{r[0]} | {r[1]} | {r[2]} |')
    steps = []
    if a.steps:
        steps = _pool([(b, m) for b in boards for m in ('off', 'feedback')], _steps, a.jobs)
        print('\n| board | feedback: s to 10x after full amplitude | after omega step | '
              'after alpha step |')
        print('|---|---|---|---|')
        for b in boards:
            off = next(s for s in steps if s['board'] == b and s['mode'] == 'off')
            fb = next(s for s in steps if s['board'] == b and s['mode'] == 'feedback')
            t_full = fb['full_amplitude_s']
            cells = [time_to_ratio(fb['cycles'], off['cycles'], s0, s1)
                     for s0, s1 in ((t_full, 20.0), (20.0, 40.0), (40.0, 60.0))]
            text = ' | '.join('never' if c is None else f'{c:.1f}' for c in cells)
            print(f'| {b} | {text} |')
    wire = []
    if a.wire:
        # One run at a time: real time needs the cores (each run has its own domain).
        wire = [_wire((b, m, a.warmup_s, a.measure_s, a.out, a.domain_id + i))
                for i, (b, m) in enumerate((b, m) for b in boards for m in modes)]
        print('\n# through the wire: gait_node -> driver_node -> pty -> sim_node (board '
              'model, servo model), separate processes, real time; the frame phase is '
              'whatever it is')
        print('| board | mode | filtered peak | unfiltered | RMS | ratio peak | ratio RMS | '
              'in process, median phase |')
        print('|---|---|---|---|---|---|---|---|')
        for b in boards:
            off = next((w for w in wire if w['board'] == b and w['mode'] == 'off'), None)
            for w in (w for w in wire if w['board'] == b):
                inproc = next((e['peak_median'] for e in table
                               if e['board'] == b and e['mode'] == w['mode']), math.nan)
                rp = off['peak'] / w['peak'] if off else math.nan
                rr = off['rms'] / w['rms'] if off else math.nan
                print(f"| {b} {BOARDS[b][0]} | {w['mode']} | {w['peak']:.1f} | "
                      f"{w['peak_unfiltered']:.1f} | {w['rms']:.1f} | {rp:.1f}x | {rr:.1f}x | "
                      f'{inproc:.1f} |')
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, 'robot_path.json'), 'w', encoding='utf-8') as f:
        json.dump({'runs': rows, 'table': table, 'steps': steps, 'wire': wire}, f, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
