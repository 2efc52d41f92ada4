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
sim.launch.py ros2_control:=true: the snake behind a real controller_manager (issue 21).

With the default stream: the gait streamed to gait_trajectory_controller.

One launch (joy:=false rviz:=false; the pad is this test's Joy on /snake/joy), in order
(ros2_control_cases.Ros2ControlCases holds 1 and 3, shared with the forward stream's test,
test_ros2_control_forward_launch.py):
(1) controller_manager reads the URDF's <ros2_control> block from robot_description, the
spawners leave joint_state_broadcaster and gait_trajectory_controller (the default stream)
active and the forward pair and joint_trajectory_controller inactive, and the pad's deadman
drives the snake forward with the hardware (TopicBasedSystem), not gait_node, publishing
joint_commands to sim_node; (2) what the hardware sends sim_node at each update is the
gait's target for the update's stamp, with the gait's velocities (every node on the system
clock: sim.launch.py's default with ros2_control); (3) `ros2 control switch_controllers` to
joint_trajectory_controller, a go-home trajectory, and back to the gait, with no commanded
joint faster than the servo (servo_max_speed_rad_s) across both switches, the gait paused
while its controller is inactive and resumed from where the joints are. At the end
launch_testing stops the launch with SIGINT: every process exits 0 and prints no traceback.
Skips with the reason where ROS or the bench's ros2_control layer is missing.
"""

import time
import unittest

from control_env import control_missing, stream_errors
import pytest
import ros_env


if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)
if control_missing():
    pytest.skip(control_missing(), allow_module_level=True)

import launch  # noqa: E402, I100
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402
from ros2_control_cases import FORWARD, Ros2ControlCases, TRAJECTORY  # noqa: E402


@pytest.mark.launch_test
def generate_test_description():
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('sim.launch.py')),
        launch_arguments={'joy': 'false', 'rviz': 'false', 'ros2_control': 'true'}.items())
    return launch.LaunchDescription([sim, launch_testing.actions.ReadyToTest()])


class TestRos2ControlLaunch(Ros2ControlCases, unittest.TestCase):

    STREAM, OTHER = TRAJECTORY, FORWARD

    def test_2_each_update_sends_the_gait_s_target_for_its_stamp(self):
        self.assertTrue(self.deadman.is_set())
        with self.ros.lock:
            n0, m0 = len(self.gait), len(self.hw)
        time.sleep(4.0)
        with self.ros.lock:
            gait = [m for _t, m in self.gait[n0:]]
            hw = [m for _t, m in self.hw[m0:]]
        self.assertGreater(len(gait), 100)
        self.assertGreater(len(hw), 1.5 * len(gait))      # every update (100 Hz), not every tick
        errors = stream_errors(gait, hw)
        self.assertGreater(len(errors), len(hw) // 2)
        # gait_trajectory_controller samples the gait's segment at each update and the
        # hardware stamps it with that update: on time, not the forward stream's half an
        # update late (12 ms). One clock for all (the system clock): the median within
        # 2 ms, the 90th percentile within 8.5 ms (a loaded machine).
        delays = sorted(abs(d) for d, _rms in errors)
        self.assertLess(delays[len(delays) // 2], 0.002, delays[-5:])
        self.assertLess(delays[9 * len(delays) // 10], 0.0085, delays[-5:])
        rms = sorted(r for _d, r in errors)
        self.assertLess(rms[len(rms) // 2], 0.005, rms[-5:])
        self.assertGreater(max(abs(v) for m in hw[-10:] for v in m.velocity), 0.1)

    def test_3_switch_to_go_home_and_back_with_no_step_above_the_servo_speed(self):
        self.switch_to_go_home_and_back_with_no_step_above_the_servo_speed()


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
