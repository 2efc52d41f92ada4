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
        [--modes off,tuned,tuned-board,feedback] [--warmup-s 20] [--measure-s 8] [--jobs 2]
        [--steps] [--wire [--only-wire] [--wire-repeats 3]] [--out bench_out/robot_path]

Path: the in-process pipeline (gait loop at 50 Hz, the realistic head IMU) with the
command path of the robot: the driver's ActuationChain and ServoLink (frames at the
board's cadence, the time each frame acts, quantisation, calibration limits) against the
board model (snake_driver.boards: line time at the baud rate, the board's interpolation and
pulse period), and the servo model of that board's servo class (snake_sim.physics.
servo_model: deadband, resolution, backlash, loop lag, torque-speed line). Boards:
ssc32 (115200 baud, HS-422 analogue servos), lx16a (115200, LX-16A bus servos), lsc (9600,
HS-422), maestro (115200, HS-5645MG digital servos). The frame phase (when the link
connects, against the gait's ticks) is swept over one frame period, and with it the phase
of a PWM board's 20 ms output pulses against the gait's ticks (sweep_phases); off runs at
phase 0.

What only the simulation has here: sim time (the link is driven on the simulation's clock,
not a thread), a set frame and pulse phase, and ground truth for the figures. --wire measures the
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


# A table tuned through the board's own path and servos (snake-tune --actuation BOARD):
# the mode 'tuned-board' is the tuned mode with it (docs/gait.md, "Tuning your own robot").
BOARD_TABLES = {'ssc32': 'head_correction_tables/n9_kn1_ssc32_hs422.yaml'}


def _mode_of(mode):
    """Return the gait_node mode a bench mode runs ('tuned-board' is 'tuned')."""
    return 'tuned' if mode == 'tuned-board' else mode


def _gait_of(board, mode, feedback_harmonics=0):
    """Return the gait overrides of a bench mode on board."""
    if mode == 'tuned-board':
        from snake_common.resources import config_path
        return (('correction_table', config_path(BOARD_TABLES[board])),)
    if feedback_harmonics and mode == 'feedback':
        return (('feedback_harmonics', feedback_harmonics),)
    return ()


def _overrides(board, phase_s, pulse_phase_s=0.0):
    baud, servo = BOARDS[board]
    return (('actuation', board), ('actuation_phase_s', float(phase_s)),
            ('actuation_baud', baud), ('servo_profile', servo),
            ('actuation_pulse_phase_s', float(pulse_phase_s)))


def sweep_phases(board, frame_period_s, n):
    """
    Return n (frame phase, pulse phase) pairs, s: the link's frames and the board's pulses.

    The gait ticks at multiples of 20 ms from 0, and without a pulse phase a PWM board's
    20 ms pulses started with them: only that one alignment was measured. The thesis gait's
    period (1.6 s) is 80 pulse periods, so the pulse staircase is locked to the gait and its
    alignment does not average out over cycles (ssc32 tuned, in process: 44 to 89 deg/s over
    the pulse phase). Both phases are swept together over one period each, the pulse phase
    in a different order (3 k mod n) so that the pairs cover both.
    """
    from snake_driver.boards import PULSE_PERIOD_S
    pulse = PULSE_PERIOD_S.get(board) or 0.0
    return [(frame_period_s * k / n, pulse * ((3 * k) % n) / n) for k in range(n)]


def _one(job):
    from snake_sim.evaluation.pipeline import PipelineRun, run_in_process
    board, mode, (phase_s, pulse_phase_s), warmup_s, measure_s, gait = job
    run = PipelineRun(mode=_mode_of(mode), profile='realistic', warmup_s=warmup_s,
                      measure_s=measure_s,
                      sim_overrides=_overrides(board, phase_s, pulse_phase_s),
                      gait_overrides=gait)
    t0 = time.perf_counter()
    m = run_in_process(run)
    y = m['head_yaw_rate_deg_s']
    return {'board': board, 'mode': mode, 'phase_s': phase_s, 'pulse_phase_s': pulse_phase_s,
            'peak': y['peak'],
            'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
            'speed_m_s': m['speed_m_s'], 'wall_s': time.perf_counter() - t0}


def _wire(job):
    from snake_sim.evaluation.pipeline import PipelineRun, run_nodes
    board, mode, warmup_s, measure_s, out, domain, repeat = job
    baud, servo = BOARDS[board]
    run = PipelineRun(mode=_mode_of(mode), profile='realistic', clock='real_time',
                      warmup_s=warmup_s, measure_s=measure_s, wire=board, wire_baud=baud,
                      sim_overrides=(('servo_profile', servo),),
                      gait_overrides=_gait_of(board, mode))
    t0 = time.perf_counter()
    rep = run_nodes(run, os.path.join(out, 'wire', f'{board}-{mode}-{repeat}'),
                    domain_id=domain)
    y = rep['head_yaw_rate_deg_s']
    return {'board': board, 'mode': mode, 'path': 'wire', 'repeat': repeat, 'peak': y['peak'],
            'peak_unfiltered': y['peak_unfiltered'], 'rms': y['rms'],
            'speed_m_s': rep['speed_m_s'], 'real_time_factor': rep['real_time_factor'],
            'dropped_backlog_s': rep['params']['run'].get('dropped_backlog_s'),
            'wall_s': time.perf_counter() - t0}


def per_cycle_peaks(series, rate_hz):
    """Return [(cycle start s, peak |10 Hz low-passed head yaw rate| deg/s)] per gait cycle."""
    from snake_sim.evaluation.metrics import lowpass
    yr = np.degrees(np.abs(lowpass(np.asarray(series['head_yaw_rate']), rate_hz)))
    ph = np.asarray(series['phase'], dtype=float)
    t = np.asarray(series['t'], dtype=float)
    out: list[tuple[float, float]] = []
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


def _step_cells(steps, board):
    """Return the table cells of board's step runs: s to 10x after each of the three stages."""
    off = next(s for s in steps if s['board'] == board and s['mode'] == 'off')
    fb = next(s for s in steps if s['board'] == board and s['mode'] == 'feedback')
    cells = [time_to_ratio(fb['cycles'], off['cycles'], s0, s1)
             for s0, s1 in ((fb['full_amplitude_s'], 20.0), (20.0, 40.0), (40.0, 60.0))]
    return ' | '.join('never' if c is None else f'{c:.1f}' for c in cells)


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
                    'processes, a pty, real time (--wire-repeats runs per board and mode)')
    ap.add_argument('--wire-repeats', type=int, default=3,
                    help='runs per board and mode through the wire (the frame and pulse '
                    'phases are new each run; the table gives worst / median / best)')
    ap.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 57)))
    ap.add_argument('--only-wire', action='store_true', help='skip the in-process sweep')
    ap.add_argument('--out', default='bench_out/robot_path')
    ap.add_argument('--feedback-harmonics', type=int, default=0,
                    help="feedback's harmonics (gait_node's feedback_harmonics; 0: its "
                         'default); the rows say so')
    ap.add_argument('--write-docs', metavar='MD', default=None,
                    help='also write the tables as a Markdown page (docs/robot_path.md)')
    ap.add_argument('--from-json', metavar='JSON', nargs='+', default=None,
                    help="render --write-docs from earlier runs' robot_path.json (their "
                         'tables one after the other), running nothing')
    a = ap.parse_args(argv)
    if a.from_json:
        data: dict[str, list] = {'table': [], 'steps': [], 'wire': []}
        for path in a.from_json:
            with open(path, encoding='utf-8') as f:
                one = json.load(f)
            data.setdefault('args', one.get('args', {}))
            for key in ('table', 'steps', 'wire'):
                seen = {(e['board'], e['mode']) for e in data[key]}
                data[key] += [e for e in one.get(key) or ()
                              if (e['board'], e['mode']) not in seen]
        _write_docs(a.write_docs or '-', data)
        return 0
    boards = [b for b in a.boards.split(',') if b]
    modes = [m for m in a.modes.split(',') if m]
    from snake_driver.link import frame_budget
    from snake_driver.protocols import make_protocol
    jobs = []
    for b in boards:
        proto = make_protocol(b)
        period = frame_budget(proto, list(range(16)), 50.0, BOARDS[b][0])[0]
        for m in modes:
            phases = [(0.0, 0.0)] if m == 'off' else sweep_phases(b, period, a.phases)
            if m == 'tuned-board' and b not in BOARD_TABLES:
                continue
            gait = _gait_of(b, m, a.feedback_harmonics)
            jobs += [(b, m, ph, a.warmup_s, a.measure_s, gait) for ph in phases]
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
            label = f'{m} ({a.feedback_harmonics} harmonics)' \
                if a.feedback_harmonics and m == 'feedback' else m
            entry = {'board': b, 'baud': BOARDS[b][0], 'servo': BOARDS[b][1], 'mode': label,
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
            print(f'| {b} {BOARDS[b][0]} | {BOARDS[b][1]} | {label} | {pk[-1]:.1f} / '
                  f'{np.median(pk):.1f} / {pk[0]:.1f} | {unf:.1f} | {rms:.1f} | '
                  f'{r[0]} | {r[1]} | {r[2]} |')
    steps = []
    if a.steps:
        steps = _pool([(b, m) for b in boards for m in ('off', 'feedback')], _steps, a.jobs)
        print('\n| board | feedback: s to 10x after full amplitude | after omega step | '
              'after alpha step |')
        print('|---|---|---|---|')
        for b in boards:
            print(f'| {b} | {_step_cells(steps, b)} |')
    wire: list[dict] = []
    if a.wire:
        # One run at a time: real time needs the cores (each run has its own domain). The
        # repeats go round the configurations, so that a slow change of the machine's load
        # spreads over all of them.
        configs = [(b, m) for b in boards for m in modes
                   if m != 'tuned-board' or b in BOARD_TABLES]
        jobs_w = [(b, m, r) for r in range(max(1, a.wire_repeats)) for b, m in configs]
        wire = [_wire((b, m, a.warmup_s, a.measure_s, a.out, a.domain_id + i, r))
                for i, (b, m, r) in enumerate(jobs_w)]
        print('\n# through the wire: gait_node -> driver_node -> pty -> sim_node (board '
              'model, servo model), separate processes, real time; the frame phase is '
              f'whatever it is; {max(1, a.wire_repeats)} runs each')
        print('\n'.join(_wire_rows(wire, table)))
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, 'robot_path.json'), 'w', encoding='utf-8') as f:
        json.dump({'runs': rows, 'table': table, 'steps': steps, 'wire': wire,
                   'args': vars(a)}, f, indent=1)
    if a.write_docs:
        _write_docs(a.write_docs, {'runs': rows, 'table': table, 'steps': steps,
                                   'wire': wire, 'args': vars(a)})
    return 0


def _wire_groups(wire):
    """Return {(board, mode): [runs]} of the wire runs, in their order."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for w in wire:
        groups.setdefault((w['board'], w['mode']), []).append(w)
    return groups


def _wire_rows(wire, table):
    """Return the markdown table of the wire runs: worst / median / best of each row."""
    rows = ['| board | mode | peak worst / median / best | unfiltered worst | RMS worst / '
            'median | x peak (worst) | x RMS (worst) | in process, worst / median phase | '
            'sim time dropped s |', '|---|---|---|---|---|---|---|---|---|']
    groups = _wire_groups(wire)
    for (b, m), runs in groups.items():
        peaks = sorted(w['peak'] for w in runs)
        rms = sorted(w['rms'] for w in runs)
        off = groups.get((b, 'off'))
        off_peak = float(np.median([w['peak'] for w in off])) if off else None
        off_rms = float(np.median([w['rms'] for w in off])) if off else None
        e = next((e for e in table if e['board'] == b and e['mode'] == m), None)
        inproc = f"{e['peak_worst']:.1f} / {e['peak_median']:.1f}" if e else '-'
        dropped = max((w.get('dropped_backlog_s') or 0.0) for w in runs)
        rows.append(
            f'| {b} {BOARDS[b][0]} | {m} | {peaks[-1]:.1f} / {float(np.median(peaks)):.1f} / '
            f"{peaks[0]:.1f} | {max(w['peak_unfiltered'] for w in runs):.1f} | "
            f'{rms[-1]:.1f} / {float(np.median(rms)):.1f} | '
            f"{_fmt(off_peak / peaks[-1] if off_peak else None, suffix='x')} | "
            f"{_fmt(off_rms / rms[-1] if off_rms else None, suffix='x')} | {inproc} | "
            f'{dropped:.2f} |')
    return rows


def _fmt(x, spec='.1f', suffix=''):
    return '-' if x is None or (isinstance(x, float) and not math.isfinite(x)) \
        else f'{x:{spec}}{suffix}'


def _write_docs(path, data):
    """Write the page of docs/robot_path.md from a run's data (path '-': stdout)."""
    args = data.get('args', {})
    lines = [
        "# Through the robot's path", '',
        'Generated by `bench/robot_path.py --write-docs docs/robot_path.md` (its header says '
        'how); do not edit by hand. Thesis gait (alpha 41.04 deg, omega 1.25 pi rad/s), '
        'realistic head IMU (100 Hz, 30 ms late, gyro noise and bias, a 42 Hz gyro filter, no '
        'orientation), flat '
        "ground; head yaw rate in deg/s from the simulation's ground truth (the robot has no "
        'such sensor): "peak" after a 10 Hz zero-phase low-pass, "unfiltered" the raw peak, '
        'RMS of the filtered rate; x = off / this on the same path. Each board drives the '
        'servo model of its servo class (snake_sim/physics/servo_model.py, docs/hardware.md: '
        'deadband, resolution, backlash, loop lag, the torque-speed line). "tuned" uses the '
        "packaged table (tuned on the simulation's ideal path and servo); \"tuned-board\" "
        "the board's own table, tuned through this path and these servos (snake-tune "
        '--pipeline --actuation BOARD --sim servo_profile=SERVO: config/'
        'head_correction_tables/n9_kn1_ssc32_hs422.yaml).', '',
        '## In process, at ten frame phases', '',
        "The driver's own ActuationChain and ServoLink (stamped commands, the time each frame "
        'acts, quantisation, calibration limits) write their bytes to the board model '
        "(snake_driver/boards.py: line time at the baud rate, the board's interpolation, "
        "the pulse period), in one process on the simulation's clock. What only the "
        'simulation has here: sim time (lockstep, no scheduling jitter) and a set frame '
        f'phase, swept over one frame period. {args.get("warmup_s", 20):g} s warm-up, '
        f'{args.get("measure_s", 8):g} s measured; off at phase 0.', '',
        '| board | servo | mode | peak worst / median / best | unfiltered worst | RMS worst '
        '| x peak (worst) | x unfiltered (worst) | x RMS (worst) |',
        '|---|---|---|---|---|---|---|---|---|']
    for e in data.get('table', ()):
        lines.append(
            f"| {e['board']} {e['baud']} | {e['servo']} | {e['mode']} | "
            f"{e['peak_worst']:.1f} / {e['peak_median']:.1f} / {e['peak_best']:.1f} | "
            f"{e['unfiltered_worst']:.1f} | {e['rms_worst']:.1f} | "
            f"{_fmt(e.get('ratio_peak'), suffix='x')} | "
            f"{_fmt(e.get('ratio_unfiltered'), suffix='x')} | "
            f"{_fmt(e.get('ratio_rms'), suffix='x')} |")
    steps = data.get('steps') or []
    if steps:
        lines += ['', '## From the first cycle, and after a step', '',
                  'In process as above (frame phase 0), 60 s from standing: omega 1.25 pi -> '
                  "pi rad/s at 20 s, alpha 41 -> 30 deg at 40 s. Seconds until a gait cycle's "
                  "peak is 10x below the median of off's cycles over the same stage "
                  '("never": not within the stage).', '',
                  '| board | feedback: s to 10x after full amplitude | after the omega step | '
                  'after the alpha step |', '|---|---|---|---|']
        boards = sorted({s['board'] for s in steps}, key=list(BOARDS).index)
        for b in boards:
            lines.append(f'| {b} | {_step_cells(steps, b)} |')
    wire = data.get('wire') or []
    if wire:
        n = max(len(v) for v in _wire_groups(wire).values())
        lines += ['', '## Through the wire', '',
                  "gait_node -> driver_node -> a pseudo-terminal -> sim_node's board model -> "
                  'PyBullet, as separate processes in real time on this machine (what '
                  'launch/hil.launch.py runs); the frame and pulse phases are whatever they '
                  f'are, new each run. {n} run{"s" if n != 1 else ""} per row, '
                  f'{args.get("warmup_s", 20):g} s warm-up, {args.get("measure_s", 8):g} s '
                  'measured; x = the median of off\'s runs / the worst run; "in process" is '
                  'the worst / median phase of the table above.', '']
        lines += _wire_rows(wire, data.get('table', ()))
        pairs: list[tuple[float, float]] = []
        for (b, m), runs in _wire_groups(wire).items():
            inproc = next((e['peak_median'] for e in data.get('table', ())
                           if e['board'] == b and e['mode'] == m), None)
            if inproc:
                pairs.append((float(np.median([w['peak'] for w in runs])), float(inproc)))
        close = sum(abs(y - x) <= 0.15 * x for x, y in pairs)
        lines += ['', "The in-process median phase within 15 % of the wire's median run: "
                  f'{close} of {len(pairs)} rows.']
    text = '\n'.join(lines) + '\n'
    if path == '-':
        sys.stdout.write(text)
    else:
        with open(path, 'w', encoding='utf-8') as f:
            f.write(text)


if __name__ == '__main__':
    sys.exit(main())
