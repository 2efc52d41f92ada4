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
snake-sim: run the gait on the simulated snake in one process, no ROS needed.

    snake-sim --duration-s 20 --omega 3.9 --alpha-deg 41 --correction kinematic --out results/
    snake-sim --compare --duration-s 16 --out results     # uncorrected vs corrected

Writes report.json (metrics under fixed keys, docs/simulation.md), plots, the head-camera
video and a rosbag2 (MCAP). Exit status: 0 done, 2 bad arguments, 1 failure.
"""

import argparse
import math
import os
import sys
import time

from snake_common.cli_support import ArgumentParser, finite, in_degrees, make_dirs, parse_args
from snake_common.cli_support import from_field, positive, run_main

EPILOG = """\
outputs (in --out; with --compare one folder per run plus compare/):
  report.json        parameters and metrics (head_yaw_rate_deg_s.peak/.rms, speed_m_s,
                     body_lengths_per_cycle, heading_drift_deg_per_cycle,
                     camera_shift_px_per_frame.rms/.peak, real_time_factor, ...)
  head_yaw_rate.png  head yaw rate against time;  paths.png  top view of head and tail
  head_camera.mp4    the head camera (H.264);  bag/  rosbag2 (MCAP) of the run's topics
  index.html         all of it as a page: open it in a browser (videos inline)
  compare/index.md   the comparison table, overlaid plots, side-by-side video (and
                     index.html); learning.png: the peak head yaw rate cycle by cycle
"""


_positive = positive   # the shared argument types (snake_common.cli_support)
_finite = finite


def add_gait_arguments(ap, omega_default=1.25 * math.pi,
                       omega_help='temporal frequency, rad/s (default 1.25 pi = 3.927)'):
    """Add snake-sim's gait options (the starting GaitParams) to ap; returns the group."""
    from snake_gait.correction_modes import correction_modes
    from snake_gait.gaits import gait_names
    from snake_gait.params import GaitParams
    gp = GaitParams()     # the defaults are GaitParams' (snake_common.fields), stated once
    g = ap.add_argument_group('gait')
    g.add_argument('--gait', choices=gait_names(), default=gp.gait,
                   help=f'the gait (default {gp.gait}); its ground and amplitude default to '
                   "those it is measured at (docs/gait.md, 'Gaits')")
    g.add_argument('--omega', type=_finite, default=omega_default, help=omega_help)
    amp = g.add_mutually_exclusive_group()
    amp.add_argument('--alpha-deg', dest='alpha', type=_finite, default=None,
                     help='joint amplitude, deg (default: from --winding-deg)')
    amp.add_argument('--winding-deg', dest='winding', type=_finite, default=None,
                     help='winding angle a, deg (default 60: the thesis gait, alpha 41.04; '
                     "other gaits: the gait's own alpha)")
    g.add_argument('--kn', type=_positive(float), default=gp.kn,
                   help=f'body waves (default {gp.kn:g})')
    gamma_deg = math.degrees(gp.gamma)
    g.add_argument('--gamma-deg', dest='gamma', type=_finite, default=gamma_deg,
                   help=f'joint bias, deg; positive turns left (default {gamma_deg:g})')
    g.add_argument('--correction', choices=correction_modes(), default=None,
                   help="head correction (default 'off'; with --compare the corrected run "
                   "uses this, default 'kinematic')")
    g.add_argument('--correction-gain', dest='g', type=_finite, default=gp.correction_gain,
                   help=f"coupling gain g ('fixed'; default {gp.correction_gain})")
    g.add_argument('--correction-phase', dest='h', type=_finite, default=gp.correction_phase,
                   help=f"coupling phase h, in units of beta ('fixed'; default "
                   f'{gp.correction_phase})')
    g.add_argument('--n-segments', **from_field(GaitParams, 'n_segments'),
                   help=f'rigid segments (default {gp.n_segments})')
    g.add_argument('--omega-accel-rad-s2', dest='omega_accel', type=_positive(float),
                   default=None, help='start-up ramp of omega, rad/s^2 (default: the gait '
                   f'default, {gp.omega_accel_rad_s2})')
    g.add_argument('--alpha-rate-rad-s', dest='alpha_rate', type=_positive(float),
                   default=None, help='start-up ramp of alpha, rad/s (default: the gait '
                   f'default, {gp.alpha_rate_rad_s})')
    g.add_argument('--settle-cycles', type=_finite, default=1.0,
                   help='cycles after the ramp before the metrics window opens (default 1)')
    return g


def add_simulation_arguments(ap, duration_default=20.0,
                             duration_help='simulated time per run, s (default 20)'):
    """Add snake-sim's simulation and camera options to ap."""
    from snake_sim.physics.params import GROUND_MODELS, SCENE_OBJECTS, SimNodeSettings
    from snake_sim.physics.params import SimParams
    # The defaults are SimParams' and (scene, actuation, baud) sim_node's, stated once.
    sp, node = SimParams(), SimNodeSettings()
    s = ap.add_argument_group('simulation')
    # At most what an episode takes (snake_sim.evaluation.episode): a usage error, exit 2.
    s.add_argument('--duration-s', dest='duration', type=_positive(float, 1e5, 's'),
                   default=duration_default,
                   help=duration_help)
    s.add_argument('--ground', choices=GROUND_MODELS, default=None,
                   help="default: the gait's ground (wheels for serpentine, isotropic for "
                   'the others)')
    s.add_argument('--scene', default=node.scene,
                   help='objects, comma separated: flat (none) or any of '
                   f"{', '.join(SCENE_OBJECTS)} (default {node.scene})")
    s.add_argument('--start-heading-deg', dest='start_heading', type=_finite,
                   default=math.degrees(sp.start_heading_rad),
                   help="robot's start heading in the world, deg")
    s.add_argument('--physics-rate-hz', dest='physics_rate',
                   **from_field(SimParams, 'physics_rate_hz'),
                   help=f'Hz (default {sp.physics_rate_hz:g})')
    s.add_argument('--command-rate-hz', dest='command_rate', type=_positive(float),
                   default=None,
                   help='gait command rate, Hz (default: every physics step; 50 with '
                   '--pipeline)')
    s.add_argument('--pipeline', action='store_true',
                   help='run gait and simulation as the ROS nodes do, in one process: gait '
                   'ticks at --command-rate-hz (50 Hz), the servos follow each command by its '
                   'velocity, the gait reads the modelled head IMU (its samples late, noisy, '
                   'biased as --profile says)')
    s.add_argument('--actuation', **from_field(SimNodeSettings, 'actuation'),
                   help='with --pipeline: the command path to the servos: ideal (each command '
                   'followed at every physics step, only the simulation has it) or a board '
                   "(the driver's actuation chain and link, frames at its cadence, the board "
                   'model: what a robot with that controller gets)')
    s.add_argument('--baud', **from_field(SimNodeSettings, 'actuation_baud'),
                   help='with --actuation BOARD: its line speed, bit/s (default: the '
                   "protocol's; the LSC boards ship at 9600)")
    s.add_argument('--profile', default='ideal',
                   help='sensor and servo profile: ideal (exact IMU) or a name in '
                   'config/profiles, e.g. realistic (100 Hz IMU 30 ms late, gyro noise and '
                   'bias, no orientation)')
    s.add_argument('--servo-max-speed-rad-s', dest='servo_speed',
                   **from_field(SimParams, 'servo_max_speed_rad_s'),
                   help=f'servo speed limit, rad/s (default {sp.servo_max_speed_rad_s:g})')
    s.add_argument('--servo-max-torque-n-m', dest='servo_torque',
                   **from_field(SimParams, 'servo_max_torque_n_m'),
                   help=f'servo torque limit, N m (default {sp.servo_max_torque_n_m:g})')
    c = ap.add_argument_group('camera')
    c.add_argument('--no-camera', action='store_true',
                   help='no head camera (fastest; no video, no camera metrics)')
    size = f'{sp.camera_width_px}x{sp.camera_height_px}'
    c.add_argument('--camera-size-px', dest='camera_size', default=size,
                   help=f'WxH px (default {size})')
    # Rounded: in degrees the field's radians(57.8) is 57.79999999999999 (the same camera).
    c.add_argument('--camera-hfov-deg', dest='camera_fov', type=_positive(float),
                   default=round(math.degrees(sp.camera_hfov_rad), 10),
                   help='horizontal field of view, deg')
    c.add_argument('--camera-rate-hz', dest='camera_rate', type=_positive(float),
                   default=sp.camera_rate_hz,
                   help=f'frames per second (default {sp.camera_rate_hz:g})')


def build_parser():
    """Return the argument parser of snake-sim."""
    ap = ArgumentParser(
        prog='snake-sim', description='Simulate the snake robot (PyBullet) running its gait, '
        'and measure the head motion, speed and camera swing.',
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_gait_arguments(ap)
    add_simulation_arguments(ap)
    o = ap.add_argument_group('output')
    o.add_argument('--out', default='results', help='output folder (default results)')
    o.add_argument('--compare', action='store_true',
                   help='run uncorrected and corrected and write the comparison')
    o.add_argument('--no-bag', action='store_true', help='do not write the rosbag2')
    o.add_argument('--bag-compression', choices=('none', 'zstd'), default='none',
                   help='compress each message of the rosbag2 (default none)')
    o.add_argument('--no-video', action='store_true', help='do not write videos')
    o.add_argument('--gui', action='store_true',
                   help='open a PyBullet window (real time) with keyboard control of omega, '
                   'gamma and alpha (docs/simulation.md)')
    o.add_argument('--quiet', action='store_true', help='no progress output')
    o.add_argument('--task', choices=('gait', 'seek'), default='gait',
                   help='gait: run and measure the gait (default); seek: find the red can '
                   'with the head camera and drive to it (snake_sim/evaluation/seek_task.py, '
                   'docs/seek.md)')
    from snake_sim.evaluation.seek_task import add_seek_arguments
    add_seek_arguments(ap)
    return ap


def params_from_args(args, parser):
    """
    Return (SimParams, {label: GaitParams}) from the options of add_*_arguments.

    Bad values end in parser.error (exit status 2, one line naming the option).
    """
    from snake_gait.params import GaitParams
    from snake_sim.evaluation.gait_survey import GAIT_GROUNDS, GAIT_SETTINGS
    from snake_sim.physics.params import SimParams
    if args.ground is None:
        args.ground = GAIT_GROUNDS.get(args.gait, 'isotropic')
    if args.alpha is None and args.winding is None:
        if args.gait != 'serpentine' and args.gait in GAIT_SETTINGS:
            args.alpha = math.degrees(GAIT_SETTINGS[args.gait]['alpha'])
        else:
            args.winding = 60.0
    try:
        w, h = (int(v) for v in args.camera_size.lower().split('x'))
    except ValueError:
        parser.error(f'--camera-size-px {args.camera_size!r}: expected WxH, e.g. 160x120')
    objects = tuple(o.strip() for o in args.scene.split(',') if o.strip())
    try:
        try:
            sim = SimParams.profile(
                args.profile, n_segments=args.n_segments, ground=args.ground,
                objects=objects, start_heading_rad=math.radians(args.start_heading),
                physics_rate_hz=args.physics_rate, servo_max_speed_rad_s=args.servo_speed,
                servo_max_torque_n_m=args.servo_torque, camera_width_px=w, camera_height_px=h,
                camera_hfov_rad=math.radians(args.camera_fov), camera_rate_hz=args.camera_rate)
        except FileNotFoundError:
            raise ValueError(f'--profile {args.profile!r}: no such profile (ideal, or a file '
                             'in config/profiles: realistic)') from None
        if args.pipeline and args.command_rate is None:
            from snake_sim.evaluation.episode import PIPELINE_COMMAND_RATE_HZ
            args.command_rate = PIPELINE_COMMAND_RATE_HZ
        common = {'n_segments': args.n_segments, 'gait': args.gait, 'omega': args.omega,
                  'gamma': math.radians(args.gamma), 'correction_gain': args.g,
                  'correction_phase': args.h, 'kn': args.kn}
        if args.omega_accel is not None:
            common['omega_accel_rad_s2'] = args.omega_accel
        if args.alpha_rate is not None:
            common['alpha_rate_rad_s'] = args.alpha_rate
        if not 0.0 <= args.settle_cycles <= 100.0:
            raise ValueError(f'--settle-cycles {args.settle_cycles:g} is not allowed: it must '
                             'be in [0, 100]')
        if args.alpha is not None:
            alpha_deg, alpha_opt = args.alpha, '--alpha-deg'
        else:
            from snake_gait.serpenoid import alpha_from_winding, beta_from_kn
            alpha_deg, alpha_opt = math.degrees(alpha_from_winding(
                math.radians(args.winding), beta_from_kn(args.kn, args.n_segments))), \
                'alpha (from --winding-deg)'
        limit_deg = math.degrees(GaitParams.joint_limit_rad)
        if 0.0 <= alpha_deg <= limit_deg and alpha_deg + abs(args.gamma) > limit_deg + 1e-9:
            raise ValueError(f'{alpha_opt} {alpha_deg:.4g} + |--gamma-deg {args.gamma:g}| = '
                             f'{alpha_deg + abs(args.gamma):.4g} deg is not allowed: it must '
                             f'not exceed the joint limit, {limit_deg:g} deg')
        if args.alpha is not None:
            base = GaitParams(alpha=math.radians(args.alpha), **common)
        else:
            base = GaitParams.from_winding(math.radians(args.winding), **common)
        if args.command_rate is not None and args.command_rate > args.physics_rate:
            raise ValueError(f'--command-rate-hz {args.command_rate:g} is not allowed: it must '
                             f'not exceed --physics-rate-hz {args.physics_rate:g}')
        if getattr(args, 'compare', False):
            corr = args.correction or 'kinematic'
            if corr == 'off':
                raise ValueError("--compare needs a correction other than 'off' to compare "
                                 'against')
            gaits = {'uncorrected': base.replace(head_correction='off'),
                     'corrected': base.replace(head_correction=corr)}
        else:
            gaits = {'run': base.replace(head_correction=args.correction or 'off')}
    except ValueError as e:   # restated in the units the user typed
        parser.error(in_degrees(e, {
            'alpha': '--alpha-deg' if args.alpha is not None else 'alpha (from --winding-deg)',
            'gamma': '--gamma-deg', 'start_heading_rad': '--start-heading-deg',
            'camera_hfov_rad': '--camera-hfov-deg'}))
    return sim, gaits


class _Progress:
    """Progress lines on stderr: in place on a terminal, every few seconds otherwise."""

    def __init__(self, label, quiet):
        self.label = label
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, fraction, sim_t, wall_t):
        if self.quiet or (not self.tty and wall_t - self.last < 5.0):
            return
        self.last = wall_t
        end = '\r' if self.tty else '\n'
        sys.stderr.write(f'[{self.label}] {100 * fraction:5.1f} %  sim {sim_t:6.1f} s  '
                         f'wall {wall_t:5.1f} s{end}')
        sys.stderr.flush()

    def done(self, result):
        if self.quiet:
            return
        if self.tty:
            sys.stderr.write(' ' * 60 + '\r')
        m = result.metrics
        peak = m['head_yaw_rate_deg_s']['peak']
        sys.stderr.write(f'[{self.label}] done: {result.duration_s:g} s simulated in '
                         f'{result.wall_time_s:.1f} s ({m["real_time_factor"]:.1f}x real '
                         f'time); peak head yaw rate '
                         f'{"n/a" if peak is None else f"{peak:.1f}"} deg/s, speed '
                         f'{m["speed_m_s"] if m["speed_m_s"] is not None else float("nan"):.3f}'
                         ' m/s\n')


def _print_compare(summary):
    """Print the comparison's headline: the peaks, their windows, and the learning."""
    from snake_sim.evaluation.report_page import learning_text, window_text
    off_label, on_label = summary['runs'][0], summary['runs'][-1]
    row = summary['table']['head_yaw_rate_deg_s.peak']
    off, on = row[off_label], row[on_label]
    if off is None or not on:
        return
    w = summary['windows']
    print(f'peak head yaw rate over the last {w[off_label]["cycles"]} steady cycles of each '
          f'run: {off_label} {off:.1f} deg/s ({window_text(w[off_label])}), {on_label} '
          f'{on:.1f} deg/s ({window_text(w[on_label])}): {off / on:.1f}x lower')
    text = learning_text(summary['learning'])
    if text:
        print(f'learning: {text} (compare/learning.png)')


def main(argv=None):
    """Run snake-sim; returns the exit status (0 done, 2 bad arguments, 1 failure)."""
    return run_main('snake-sim', _main, argv)


def _main(argv):
    parser = build_parser()
    args = parse_args(parser, argv)
    if args.actuation != 'ideal' and not args.pipeline:
        parser.error(f"--actuation {args.actuation} is the robot's command path: it needs "
                     '--pipeline (50 Hz commands, as the nodes send them)')
    if args.task == 'seek':
        if args.no_camera:
            parser.error('--task seek finds the can with the head camera: it cannot run with '
                         '--no-camera')
        from snake_sim.evaluation.seek_task import run_from_args
        make_dirs(args.out)
        return run_from_args(args, parser, argv)
    sim_params, gaits = params_from_args(args, parser)
    from snake_sim.cli.keyboard import KeyboardControl
    from snake_sim.evaluation.episode import make_gait_loop, run_episode
    from snake_sim.evaluation.report import write_compare, write_run

    t0 = time.perf_counter()
    results, reports = {}, {}
    try:
        make_dirs(args.out)
        for label, gp in gaits.items():
            prog = _Progress(label, args.quiet)
            # In the window the keyboard steers the gait (snake_sim/cli/keyboard.py) through
            # gait_node's loop, as teleop_node would.
            loop = make_gait_loop(gp, sim_params, args.command_rate, args.pipeline)
            keys = KeyboardControl(loop) if args.gui else None
            res = run_episode(gp, sim_params, args.duration, camera=not args.no_camera,
                              command_rate_hz=args.command_rate, gui=args.gui,
                              real_time=args.gui, progress=prog,
                              settle_cycles=args.settle_cycles, on_step=keys, gait_loop=loop,
                              pipeline=args.pipeline, actuation=args.actuation,
                              actuation_baud=args.baud, record_topics=not args.no_bag)
            prog.done(res)
            if res.metrics['window']['cycles'] == 0 and gp.omega != 0.0:
                sys.stderr.write(
                    f'snake-sim: warning: [{label}] no whole steady gait cycle in '
                    f'{args.duration:g} s (the ramp and {args.settle_cycles:g} settling '
                    'cycles come first): the per-cycle metrics are null; use a longer '
                    '--duration-s\n')
            out_dir = os.path.join(args.out, label) if args.compare else args.out
            run_info = {'command_rate_hz': args.command_rate or sim_params.physics_rate_hz,
                        'camera': not args.no_camera, 'label': label,
                        'pipeline': args.pipeline, 'profile': args.profile,
                        'actuation': args.actuation, 'baud': args.baud}
            reports[label] = write_run(res, out_dir, run_info, label=label,
                                       bag=not args.no_bag, video=not args.no_video,
                                       bag_compression=args.bag_compression)
            results[label] = res
            if not args.compare:
                print(f'wrote {os.path.join(out_dir, "report.json")}')
        if args.compare:
            summary = write_compare(results, reports, os.path.join(args.out, 'compare'),
                                    video=not args.no_video)
            _print_compare(summary)
            print(f'wrote {os.path.join(args.out, "compare", "index.md")} and index.html')
    except KeyboardInterrupt:
        sys.stderr.write('snake-sim: interrupted\n')
        return 130
    except OSError as e:
        sys.stderr.write(f'snake-sim: error: {e}\n')
        return 1
    if not args.quiet:
        sys.stderr.write(f'snake-sim: finished in {time.perf_counter() - t0:.1f} s\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
