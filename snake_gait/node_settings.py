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
The gait and teleop nodes' own settings (not gait parameters), declared once.

Pure dataclasses with field metadata (snake_common.fields): the nodes declare their
parameters from them, and tools/param_tables.py writes the docs tables from them.
"""

import dataclasses

from snake_common.fields import field, validate


@dataclasses.dataclass(frozen=True)
class GaitNodeSettings:
    """gait_node's settings beside GaitParams: rate, watchdog, cmd_vel, ros2_control, IMU."""

    rate_hz: float = field(50.0, 'joint_commands publish rate', 'Hz', 1.0, 1000.0)
    command_timeout_s: float = field(
        0.5, 'stop (omega ramps to 0) when neither gait/command nor cmd_vel arrived for this '
        'long', 's', 0.0, 3600.0, note='0.0 disables, else at least 0.01 s',
        min_on=0.01)
    spacing_m: float = field(0.11, 'joint spacing (segment pitch): with n_segments it sizes '
                             'the derived cmd_vel gains', 'm', 0.01, 10.0, read_only=True)
    cmd_vel_omega_gain: float = field(
        0.0, 'cmd_vel: omega = gain * linear.x', '(rad/s)/(m/s)', -1000.0, 1000.0,
        note='0.0 = derived: 2 pi / (0.7 n_segments spacing_m), 9.067 for the seed robot')
    cmd_vel_gamma_gain: float = field(
        0.0, 'cmd_vel: gamma = gain * angular.z', 'rad/(rad/s)', -100.0, 100.0,
        note='0.0 = derived: spacing_m / 0.3 m/s, 0.3667 for the seed robot')
    forward_command_topic: str = field(
        '', 'ros2_control: also publish the targets as std_msgs/Float64MultiArray here '
        "(forward_command_controller, e.g. 'forward_position_controller/commands')",
        note="'' = off")
    trajectory_topic: str = field(
        '', 'ros2_control: also publish the targets as trajectory_msgs/JointTrajectory here '
        "(joint_trajectory_controller, e.g. 'joint_trajectory_controller/joint_trajectory')",
        note="'' = off")
    trajectory_stamp_offset_s: float = field(
        0.0, "ros2_control: trajectory_topic's header stamp is the tick's plus this. "
        'joint_trajectory_controller commands, at each update, its trajectory one update '
        'period ahead: with this set to that period (1 / update_rate) each update sends the '
        "gait's target for the update's own time", 's', 0.0, 1.0)
    forward_velocity_topic: str = field(
        '', 'ros2_control: also publish the target velocities as std_msgs/Float64MultiArray '
        "here (a velocity forward_command_controller, e.g. 'forward_velocity_controller/"
        "commands'), with forward_command_topic's positions", note="'' = off")
    controller_manager: str = field(
        '', 'ros2_control: the controller_manager to ask (list_controllers, 5 Hz) whether '
        "forward_command_topic's controller (else trajectory_topic's) is active; while it is "
        'not, those topics are silent; then they hold where joint_states has the joints and '
        'fade into the gait',
        note="'' = always publish", read_only=True)
    controller_joints: tuple = field(
        (), 'ros2_control: the joints of the controller, in its order (its `joints` '
        'parameter)', note='default: every joint, in gait order', check=False)
    imu_timeout_s: float = field(
        0.2, 'head/imu: a header stamp older than this (or in the future) is not trusted for '
        "the sample's age", 's', 0.0, 10.0, note='0.0 = 1 s')
    imu_latency_s: float = field(0.01, 'head/imu: assumed age on arrival of a sample whose '
                                 'header stamp is not usable', 's', 0.0, 1.0)

    def __post_init__(self):
        validate(self)


@dataclasses.dataclass(frozen=True)
class TeleopNodeSettings:
    """teleop_node's settings beside TeleopParams."""

    gait_node: str = field('gait_node', 'name of the gait node whose gait and head_correction '
                           'parameters the buttons set; relative names resolve in the '
                           'namespace of this node', read_only=True)

    def __post_init__(self):
        validate(self)
