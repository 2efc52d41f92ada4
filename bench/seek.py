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
Go to the can, measured: seeded starts x head-correction modes, and the detector's time.

Each run is `snake-sim --task seek --seed N --correction MODE` (snake_sim.evaluation.seek_task,
in process: the gait at 50 Hz on the realistic head IMU, the camera at 15 fps 160x120, the
detector, and seek_node's own loop, snake_seek.loop.SeekLoop, at its rate_hz of 20 Hz), the
can 2-4 m away up to 60 deg off the start heading, five distractors, a random start pose.
Success: arrived within --duration-s (90 s) of sim time with the true gap within the stop
distance + 0.15 m. Then the detector alone: ms per 160x120 frame over frames rendered along
a run (p50, p99), with nothing else running.

    python bench/seek.py                                  # 20 starts x off, tuned, feedback
    python bench/seek.py --starts 5 --modes tuned --jobs 2
    python bench/seek.py --markdown docs/seek/table.md --save-runs results/seek_bench
    python bench/seek.py --modes tuned --seek-set turn_gain=1.6     # a tuning trial

--jobs runs that many processes (niced by 5: the machine is shared).
"""

import argparse
import datetime
import math
import multiprocessing
import os
import platform
import statistics
import sys
import time
import typing

import numpy as np


def _nice():
    try:
        os.nice(5)
    except OSError:
        pass


def _run(job):
    from snake_sim.evaluation.seek_task import run_seek, SeekTask, write_seek
    from snake_sim.evaluation.seek_task import seek_params
    from snake_sim.physics.seek_scene import random_layout
    seed, mode, duration, save, overrides = job
    task = SeekTask(layout=random_layout(seed), mode=mode, duration_s=duration,
                    seek=seek_params(overrides))
    result = run_seek(task, video=False)
    if save:
        write_seek(result, task, os.path.join(save, f'{mode}_seed{seed:02d}'), video=False)
    return seed, mode, result.report


def detector_timing(frames=300, passes=3):
    """
    Return the red-can detector's time per rendered 160x120 frame, ms, as a dict.

    Wall-clock and process CPU time (p50, p99) over passes x frames detections: on a shared
    machine the wall clock's tail holds the time other processes took the core.
    """
    from snake_common.resources import config_path
    from snake_seek.detector import load_detector
    from snake_sim.physics.params import SimParams
    from snake_sim.physics.seek_scene import build_seek_scene, random_layout
    from snake_sim.physics.sim import SnakeSim
    from snake_sim.messages import camera_info_matrices
    det = load_detector(config_path('seek/red_can.yaml'))
    images = []
    for seed in range(6):
        layout = random_layout(seed)
        sp = layout.sim_params(SimParams())
        with SnakeSim(sp) as sim:
            build_seek_scene(sim.client, layout)
            for i in range(frames // 6):
                # Turn the head across the scene: frames with and without the can.
                sim.set_joint_targets([0.6 * math.sin(i * 0.2)], names=['joint_1_yaw'])
                sim.step(4)
                images.append(sim.render_camera())
    k = camera_info_matrices(160, 120, SimParams().camera_hfov_rad)[0]
    for img in images[:20]:
        det.detect(img, k)          # warm-up
    wall, cpu = [], []
    found = 0
    for _ in range(passes):
        for img in images:
            t0, c0 = time.perf_counter(), time.process_time()
            d = det.detect(img, k)
            cpu.append(1e3 * (time.process_time() - c0))
            wall.append(1e3 * (time.perf_counter() - t0))
            found += d.found
    return {'wall_p50_ms': float(np.percentile(wall, 50)),
            'wall_p99_ms': float(np.percentile(wall, 99)),
            'cpu_p50_ms': float(np.percentile(cpu, 50)),
            'cpu_p99_ms': float(np.percentile(cpu, 99)),
            'images': len(images), 'detections': len(wall),
            'found_share': found / len(wall)}


def _timing_text(t):
    return (f"Detector (red can, 160x120, {t['detections']} detections on {t['images']} "
            f"rendered frames, {100 * t['found_share']:.0f} % with the can): wall clock p50 "
            f"{t['wall_p50_ms']:.3f} ms, p99 {t['wall_p99_ms']:.3f} ms; CPU time p50 "
            f"{t['cpu_p50_ms']:.3f} ms, p99 {t['cpu_p99_ms']:.3f} ms per frame")


def summarize(reports, modes, starts):
    """Return {mode: summary dict} of the runs' reports ({(seed, mode): report})."""
    out = {}
    for mode in modes:
        rs = [reports[(s, mode)] for s in starts if (s, mode) in reports]
        reached = [r for r in rs if r['reached']]
        times = [r['time_to_reach_s'] for r in reached]
        paths = [r['path_length_m'] for r in reached]
        det = [r['detection_rate'] for r in rs if r['detection_rate'] is not None]
        det_in = [r['detection_rate_in_view'] for r in rs
                  if r['detection_rate_in_view'] is not None]
        err = [r['bearing_error_deg']['p50'] for r in rs
               if r['bearing_error_deg']['p50'] is not None]
        ms99 = [r['detector_ms']['p99'] for r in rs if r['detector_ms']['p99'] is not None]
        starts_s = [r['gait_start_s'] for r in rs if r.get('gait_start_s') is not None]
        out[mode] = {
            'runs': len(rs), 'reached': len(reached),
            'median_gait_start_s': statistics.median(starts_s) if starts_s else None,
            'failed_seeds': [s for s in starts if (s, mode) in reports
                             and not reports[(s, mode)]['reached']],
            'median_time_s': statistics.median(times) if times else None,
            'median_path_m': statistics.median(paths) if paths else None,
            'detection_rate': statistics.mean(det) if det else None,
            'detection_rate_in_view': statistics.mean(det_in) if det_in else None,
            'bearing_error_p50_deg': statistics.median(err) if err else None,
            'detector_p99_ms_in_run': max(ms99) if ms99 else None,
            'search_s': statistics.mean(r['state_time_s']['search'] for r in rs) if rs
            else None,
            'lost_s': statistics.mean(r['state_time_s']['lost'] for r in rs) if rs else None}
    return out


def _f(v, fmt):
    return '-' if v is None else format(v, fmt)


def table(summary, duration):
    """Return the markdown table of the summary."""
    lines = [f'| correction | reached within {duration:g} s | median time to reach (s) '
             '| of which gait start-up (s) | median path (m) | detection rate '
             '| detected when in view | bearing error p50 (deg) '
             '| mean time lost / searching (s) | failed seeds |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for mode, s in summary.items():
        lines.append(
            f"| {mode} | {s['reached']} / {s['runs']} | {_f(s['median_time_s'], '.1f')} "
            f"| {_f(s['median_gait_start_s'], '.1f')} "
            f"| {_f(s['median_path_m'], '.2f')} "
            f"| {_f(None if s['detection_rate'] is None else 100 * s['detection_rate'], '.0f')} % "
            f"| {_f(None if s['detection_rate_in_view'] is None else 100 * s['detection_rate_in_view'], '.0f')} % "   # noqa: E501
            f"| {_f(s['bearing_error_p50_deg'], '.2f')} "
            f"| {_f(s['lost_s'], '.1f')} / {_f(s['search_s'], '.1f')} "
            f"| {', '.join(str(x) for x in s['failed_seeds']) or '-'} |")
    return '\n'.join(lines) + '\n'


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--starts', type=int, default=20, help='seeded starts 0 .. N-1 (default 20)')
    ap.add_argument('--first-seed', type=int, default=0)
    ap.add_argument('--modes', default='off,tuned,feedback',
                    help='head-correction modes, comma separated (default off,tuned,feedback)')
    ap.add_argument('--duration-s', dest='duration', type=float, default=90.0,
                    help='sim time allowed, s')
    ap.add_argument('--jobs', type=int, default=1, help='processes (default 1)')
    ap.add_argument('--markdown', default=None, help='also write the table here (markdown)')
    ap.add_argument('--save-runs', default=None,
                    help="write each run's report.json and path plot under this folder")
    ap.add_argument('--no-timing', action='store_true', help='skip the detector timing')
    ap.add_argument('--timing-only', action='store_true', help='only the detector timing')
    ap.add_argument('--seek-set', action='append', default=[], metavar='NAME=VALUE',
                    help='a seek behaviour parameter for every run (SeekParams), repeatable')
    args = ap.parse_args(argv)
    modes = [m.strip() for m in args.modes.split(',') if m.strip()]
    starts = list(range(args.first_seed, args.first_seed + args.starts))

    timing = None
    if not args.no_timing:
        timing = detector_timing()
        print(_timing_text(timing), flush=True)
        if args.timing_only:
            return 0

    from snake_sim.evaluation.seek_task import seek_params
    try:
        seek_params(args.seek_set)
    except ValueError as e:
        ap.error(str(e))
    jobs = [(s, m, args.duration, args.save_runs, tuple(args.seek_set)) for m in modes
            for s in starts]
    print(f'{len(jobs)} runs ({len(starts)} starts x {", ".join(modes)}), up to '
          f'{args.duration:g} s sim each, --jobs {args.jobs}', flush=True)
    reports = {}
    t0 = time.perf_counter()
    results: typing.Iterator
    if args.jobs > 1:
        pool = multiprocessing.get_context('spawn').Pool(args.jobs, initializer=_nice)
        results = pool.imap_unordered(_run, jobs)
    else:
        _nice()
        pool = None
        results = map(_run, jobs)
    try:
        for k, (seed, mode, r) in enumerate(results, start=1):
            reports[(seed, mode)] = r
            verdict = (f"reached in {r['time_to_reach_s']:5.1f} s" if r['reached']
                       else f"NOT reached (final gap {r['final_gap_m']:.2f} m)")
            print(f'[{k:3d}/{len(jobs)}] {mode:9s} seed {seed:2d} '
                  f"(can {r['layout']['can_distance_m']:.2f} m, "
                  f"{r['layout']['can_bearing_deg']:+5.1f} deg): {verdict}, detected "
                  f"{100 * r['detection_rate']:3.0f} % of frames  "
                  f'[{time.perf_counter() - t0:6.0f} s]', flush=True)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    summary = summarize(reports, modes, starts)
    text = table(summary, args.duration)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    cmd = 'python bench/seek.py ' + ' '.join(sys.argv[1:] if argv is None else argv)
    header = (f'Measured {stamp} on {platform.node() or "this machine"} '
              f'({os.cpu_count()} cores, shared), `{cmd.strip()}`, '
              f'{time.perf_counter() - t0:.0f} s wall for the runs.\n\n')
    if timing:
        header += _timing_text(timing) + ', measured before the runs.\n\n'
    print()
    print(header + text)
    if args.markdown:
        with open(args.markdown, 'w') as f:
            f.write(header + text)
        print(f'wrote {args.markdown}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
