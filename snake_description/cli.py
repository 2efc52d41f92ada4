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
snake-urdf: print (or write) the snake's URDF, the one sim_node and RViz use.

    snake-urdf                       # 9 segments, to standard output
    snake-urdf --n-segments 12 --out urdf/snake.urdf
    snake-urdf --ros2-control topic   # + a <ros2_control> block (TopicBasedSystem, /snake/...)
"""

import math
import sys

from snake_common.body import BodyGeometry
from snake_common.cli_support import ArgumentParser, in_degrees, parse_args, run_main
from snake_common.joints import DEFAULT_N_SEGMENTS
from snake_description.urdf import build_urdf, ROS2_CONTROL_HARDWARE


def main(argv=None):
    """Print or write the URDF; returns 0, 2 for a bad argument, 1 if the file fails."""
    return run_main('snake-urdf', _main, argv)


def build_parser():
    """Return the argument parser of snake-urdf."""
    ap = ArgumentParser(prog='snake-urdf',
                        description="Print the snake robot's URDF (generated).")
    ap.add_argument('--n-segments', type=int, default=DEFAULT_N_SEGMENTS,
                    help=f'segments (default {DEFAULT_N_SEGMENTS})')
    body = BodyGeometry()      # the defaults (snake_common.body)
    ap.add_argument('--spacing-m', dest='spacing', type=float, default=body.spacing_m,
                    help=f'joint spacing, m (default {body.spacing_m:g})')
    ap.add_argument('--segment-mass-kg', dest='segment_mass', type=float,
                    default=body.segment_mass_kg,
                    help=f'mass of a segment, kg (default {body.segment_mass_kg:g})')
    limit_deg = math.degrees(body.joint_limit_rad)
    ap.add_argument('--joint-limit-deg', dest='joint_limit', type=float, default=limit_deg,
                    help=f'+- deg, both axes (default {limit_deg:g})')
    ap.add_argument('--no-sensor-frames', action='store_true',
                    help='leave out the head camera and IMU frames')
    ap.add_argument('--ros2-control', choices=sorted(ROS2_CONTROL_HARDWARE), default=None,
                    help='add a <ros2_control> block for every joint with this hardware: '
                         'topic (topic_based_ros2_control/TopicBasedSystem), '
                         'joint_state_topic (JointStateTopicSystem, stock Jazzy), '
                         'mock (mock_components/GenericSystem)')
    ap.add_argument('--namespace', default='snake',
                    help="the snake's ROS namespace: the topic-based hardware's topics are "
                         '/<namespace>/joint_commands and /<namespace>/joint_states')
    ap.add_argument('--out', default='-', help='file to write (default: standard output)')
    return ap


def _main(argv):
    ap = build_parser()
    args = parse_args(ap, argv)
    try:
        text = build_urdf(n_segments=args.n_segments, spacing_m=args.spacing,
                          segment_length_m=min(BodyGeometry().segment_length_m, args.spacing),
                          segment_mass_kg=args.segment_mass,
                          joint_limit_rad=math.radians(args.joint_limit),
                          sensor_frames=not args.no_sensor_frames,
                          ros2_control=args.ros2_control,
                          ros2_control_topics=ros2_control_topics(args.namespace))
    except ValueError as e:
        ap.error(in_degrees(e, {'joint_limit_rad': '--joint-limit-deg'}))
    if args.out == '-':
        sys.stdout.write(text)
        return 0
    try:
        with open(args.out, 'w') as f:
            f.write(text)
    except OSError as e:
        sys.stderr.write(f'snake-urdf: error: --out {args.out}: cannot write this file '
                         f'({e.strerror or e})\n')
        return 1
    return 0


def ros2_control_topics(namespace):
    """Return the absolute (joint_commands, joint_states) topics of a snake in namespace."""
    prefix = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{prefix}/joint_commands', f'{prefix}/joint_states'


if __name__ == '__main__':
    sys.exit(main())
