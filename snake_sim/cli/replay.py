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
snake-replay: play a rosbag2 of joy, gait/command or joint_commands into the simulation.

    snake-replay snake_run                       # detects the topic
    snake-replay snake_run --kind joy --joy-config ps4 --correction kinematic
    snake-replay snake_run/snake_run_0.mcap --topic /robot2/gait/command --no-video

No ROS needed (rosbags reads MCAP and sqlite3). Writes what snake-sim writes (report.json,
with a "replay" section, plots, the head-camera video, a rosbag2 of the run). Exit status:
0 done, 2 bad arguments or a bag that cannot be replayed (one line on stderr), 1 failure.
"""

import argparse
import os
import sys
import time

from snake_common.cli_support import ArgumentParser, parse_args, run_main
from snake_sim.cli import sim as cli

EPILOG = """\
what is replayed (detected from the bag, or --topic / --kind):
  joint_commands  sensor_msgs/JointState on .../joint_commands: into sim_node's loop
  gait_command    sensor_msgs/JointState on .../gait/command: into gait_node's loop
                  (watchdog), its joint_commands into sim_node's loop
  joy             sensor_msgs/Joy: through the teleop core into gait_node's loop (deadman,
                  watchdog), its joint_commands into sim_node's loop
  With several, joint_commands wins over gait/command over joy. Messages are replayed by
  their receive time, from --start-offset-s of sim time; header stamps are not used.

outputs (in --out): report.json (snake-sim's keys plus "replay": bag, storage, topic,
  kind, messages used and skipped, ...), head_yaw_rate.png, paths.png, head_camera.mp4,
  bag/ (the run as a rosbag2, MCAP).
"""


def build_parser():
    """Return the argument parser of snake-replay."""
    from snake_sim.replay.runner import DEFAULT_COMMAND_TIMEOUT_S, DEFAULT_EXTRAPOLATION_S
    from snake_sim.replay.runner import DEFAULT_TAIL_S, JOY_CONFIGS, KINDS
    ap = ArgumentParser(
        prog='snake-replay', description='Replay a rosbag2 (MCAP or sqlite3) of joy, '
        'gait/command or joint_commands into the simulated snake, without ROS, and measure '
        'it as snake-sim does.', epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('bag', help='rosbag2 folder, or one .mcap / .db3 file')
    r = ap.add_argument_group('replay')
    r.add_argument('--topic', default=None, help='topic to replay (default: detected)')
    r.add_argument('--kind', choices=KINDS, default=None,
                   help='what the topic is (default: from its type and name)')
    r.add_argument('--joy-config', default='game_controller',
                   help=f'joy: controller layout, one of {", ".join(JOY_CONFIGS)} or a '
                   'teleop YAML parameter file (default game_controller)')
    r.add_argument('--command-timeout-s', dest='command_timeout', type=cli._finite,
                   default=DEFAULT_COMMAND_TIMEOUT_S,
                   help="joy, gait_command: the gait node's watchdog, s; 0 disables "
                   f'(default {DEFAULT_COMMAND_TIMEOUT_S:g})')
    r.add_argument('--extrapolation-s', dest='extrapolation', type=cli._finite,
                   default=DEFAULT_EXTRAPOLATION_S,
                   help="sim_node's command_extrapolation_s: the servo targets follow each "
                   'joint_commands velocity for this long, s; 0 holds them (default '
                   f'{DEFAULT_EXTRAPOLATION_S:g}, as sim_node)')
    r.add_argument('--start-offset-s', dest='start_offset', type=cli._finite, default=0.0,
                   help='sim time of the first message, s (default 0)')
    r.add_argument('--tail-s', dest='tail', type=cli._finite, default=DEFAULT_TAIL_S,
                   help='run on after the last message, s (default '
                   f'{DEFAULT_TAIL_S:g})')
    cli.add_gait_arguments(ap, omega_default=0.0,
                           omega_help='omega before the first command, rad/s (default 0: the '
                           'snake waits for the bag)')
    ap.set_defaults(n_segments=None)
    cli.add_simulation_arguments(ap, duration_default=None,
                                 duration_help='simulated time, s (default: the last message '
                                 '+ --tail-s)')
    o = ap.add_argument_group('output')
    o.add_argument('--out', default=os.path.join('results', 'replay'),
                   help='output folder (default results/replay)')
    o.add_argument('--no-bag', action='store_true', help='do not write the rosbag2 of the run')
    o.add_argument('--bag-compression', choices=('none', 'zstd'), default='none',
                   help='compress each message of the rosbag2 (default none)')
    o.add_argument('--no-video', action='store_true', help='do not write the video')
    o.add_argument('--gui', action='store_true',
                   help='open a PyBullet window (the bag plays at its own pace)')
    o.add_argument('--quiet', action='store_true', help='no progress output')
    return ap


def _error(text, code=2):
    sys.stderr.write(f'snake-replay: error: {text}\n')
    return code


def _same_path(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def main(argv=None):
    """
    Run snake-replay; return its exit status.

    0; 2 for a bad argument or choice of bag, topic or kind; 1 at run time: a bag file that
    is there but cannot be read, or an output that fails.
    """
    return run_main('snake-replay', _main, argv)


def _main(argv):
    from snake_sim.replay.runner import BagError, infer_n_segments, load_teleop_params
    from snake_sim.replay.runner import UnreadableBag
    from snake_sim.replay.runner import PIPELINE_RATE_HZ, read_bag, run_replay
    parser = build_parser()
    args = parse_args(parser, argv)
    try:
        recording = read_bag(args.bag, args.topic, args.kind)
    except BagError as e:
        return _error(str(e), 1 if isinstance(e, UnreadableBag) else 2)
    if _same_path(args.bag, os.path.join(args.out, 'bag')):
        return _error(f'{args.bag} is the bag this run would write (--out {args.out}): choose '
                      'another --out')
    if args.n_segments is None:
        args.n_segments = infer_n_segments(recording) or 9
    sim_params, gaits = cli.params_from_args(args, parser)
    gait = gaits['run']
    teleop = None
    if recording.kind == 'joy':
        try:
            teleop = load_teleop_params(args.joy_config)
        except ValueError as e:
            return _error(str(e))

    def warn(text):
        sys.stderr.write(f'snake-replay: warning: {text} (repeats are counted in '
                         'report.json)\n')

    from snake_sim.evaluation.report import write_json, write_run
    quiet = args.quiet
    if not quiet:
        sys.stderr.write(f'snake-replay: {len(recording.messages)} messages of '
                         f'{recording.topic} ({recording.kind}, {recording.storage}) over '
                         f'{recording.duration_s:.2f} s\n')
        for topic, kind in recording.other_inputs:
            sys.stderr.write(f'snake-replay: not replayed: {topic} ({kind}); choose it with '
                             '--topic\n')
    t0 = time.perf_counter()
    prog = cli._Progress('replay', quiet)
    try:
        result = run_replay(recording, gait, sim_params, teleop_params=teleop,
                            command_timeout_s=args.command_timeout,
                            extrapolation_s=args.extrapolation,
                            start_offset_s=args.start_offset, tail_s=args.tail,
                            duration_s=args.duration, camera=not args.no_camera,
                            command_rate_hz=args.command_rate,
                            settle_cycles=args.settle_cycles, gui=args.gui, progress=prog,
                            warn=None if quiet else warn, record_topics=not args.no_bag)
    except ValueError as e:
        return _error(str(e))
    except KeyboardInterrupt:
        sys.stderr.write('snake-replay: interrupted\n')
        return 130
    prog.done(result.episode)
    if (not quiet and recording.kind != 'joint_commands'
            and result.episode.metrics['window']['cycles'] == 0):
        sys.stderr.write('snake-replay: warning: no whole steady gait cycle (omega and alpha '
                         f'constant, after {args.settle_cycles:g} settling cycles) in the '
                         'replay: the per-cycle metrics are null\n')
    section = result.section()
    # joy, gait/command: gait_node's rate (50 Hz unless --command-rate-hz); joint_commands:
    # the servos take the targets in force at every physics step.
    default_rate = (sim_params.physics_rate_hz if recording.kind == 'joint_commands'
                    else PIPELINE_RATE_HZ)
    run_info = {'command_rate_hz': args.command_rate or default_rate,
                'camera': not args.no_camera, 'label': 'replay'}
    try:
        report = write_run(result.episode, args.out, run_info, label='replay',
                           bag=not args.no_bag, video=not args.no_video,
                           bag_compression=args.bag_compression)
        report['replay'] = section
        if recording.kind == 'joint_commands':
            report['params']['gait'] = None
        path = os.path.join(args.out, 'report.json')
        write_json(path, report)
    except OSError as e:    # FileExistsError included: an old bag/ with foreign files
        sys.stderr.write(f'snake-replay: {e}\n')
        return 1
    m = section['messages']
    print(f'replayed {m["used"]} of {m["in_topic"]} messages of {recording.topic} '
          f'({m["skipped"]} skipped, {m["not_played_after_end"]} after the end); '
          f'wrote {path}')
    if not quiet:
        sys.stderr.write(f'snake-replay: finished in {time.perf_counter() - t0:.1f} s\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
