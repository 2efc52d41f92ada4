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
The real robot's launch against the simulation: a robot set-up tried before it is wired.

    ros2 launch snake_robot hil.launch.py                        # SSC-32 at 115200
    ros2 launch snake_robot hil.launch.py protocol:=lx16a
    ros2 launch snake_robot hil.launch.py protocol:=lsc baud:=9600 seek:=true
    ros2 launch snake_robot hil.launch.py servo_profile:=hs422 --show-args

robot.launch.py runs unchanged (driver_node, gait_node, teleop_node, joy, seek with
seek:=true) with its port set to a pseudo-terminal that sim_node makes (serial_port): the
real driver_node writes its bytes to it, sim_node's board model (snake_driver.boards)
answers its queries and moves the simulated servos (snake_sim.physics.servo_model) from
its output pulses through the same calibration. sim_node runs in real time on the wall
clock (no /clock, no lockstep: the driver runs on wall time) with config/sim.yaml, the
sensor profile (profile, config/profiles/<profile>.yaml), then params_file; its
joint_states (the simulation's ground truth) go to sim/joint_states, the driver's read-back
keeps joint_states as on the robot.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.actions import GroupAction
from launch.actions import IncludeLaunchDescription
from launch.actions import OpaqueFunction
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.actions import PushRosNamespace
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'snake_robot'


def _sim_node(context):
    share = FindPackageShare(PACKAGE).perform(context)

    def arg(name):
        return LaunchConfiguration(name).perform(context)
    seek = arg('seek') == 'true'
    files = [os.path.join(share, 'config', 'sim.yaml')]
    if seek:
        files.append(os.path.join(share, 'config', 'seek.yaml'))
    files.append(os.path.join(share, 'config', 'profiles', arg('profile') + '.yaml'))
    files.append(arg('params_file'))
    overrides = {
        'serial_port': arg('port'), 'serial_protocol': arg('protocol'),
        'serial_baud': int(arg('baud') or 0),
        'serial_calibration_file': arg('calibration_file'),
        'real_time': True, 'publish_clock': False, 'lockstep': False, 'use_sim_time': False,
    }
    if arg('servo_profile'):
        overrides['servo_profile'] = arg('servo_profile')
    return [GroupAction([
        PushRosNamespace(LaunchConfiguration('namespace')),
        Node(package=PACKAGE, executable='sim_node', name='sim_node', output='screen',
             parameters=files + [overrides],
             remappings=[('joint_states', 'sim/joint_states')],
             ros_arguments=['--log-level', LaunchConfiguration('log_level')]),
    ])]


def generate_launch_description():
    """Declare the simulation's arguments, then sim_node and robot.launch.py."""
    arguments = [
        DeclareLaunchArgument(
            'port', default_value='/tmp/snake_hil_servo',
            description='where sim_node puts the symlink to its pty (driver_node port)'),
        DeclareLaunchArgument(
            'profile', default_value='realistic',
            description='sim_node sensor and servo profile, config/profiles/<profile>.yaml'),
        DeclareLaunchArgument(
            'servo_profile', default_value='',
            description='sim_node servo_profile (ideal, lx16a, hs422, hs5645mg); empty = '
                        'as the profile sets it'),
    ]
    robot = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(
            PathJoinSubstitution([FindPackageShare(PACKAGE), 'launch', 'robot.launch.py'])),
        launch_arguments={'port': LaunchConfiguration('port')}.items())
    # sim_node makes the pty; the driver retries its port until it is there.
    return LaunchDescription(arguments + [robot, OpaqueFunction(function=_sim_node)])
