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
sim.launch.py ros2_control:=true ros2_control_stream:=forward (issue 21).

The gait's ticks to the forward pair (forward_position_controller,
forward_velocity_controller).

As test_ros2_control_launch.py's test_1 and test_3 (ros2_control_cases.Ros2ControlCases:
the controllers, the pad through controller_manager; the switch to a go-home trajectory
and back with no commanded joint faster than the servo), with the forward pair active and
gait_trajectory_controller inactive; its test_2: every gait tick reaches sim_node through
controller_manager, positions and velocities as the gait computed them (or
forward_step's servo step toward them after a late tick), stamped at the
controller_manager update that took it, no earlier than the tick and within a bound.
"""

import time
import unittest

from control_env import control_missing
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
from ros2_control_cases import FORWARD, Ros2ControlCases, SERVO_MAX_SPEED_RAD_S  # noqa: E402
from ros2_control_cases import stamp_s, TRAJECTORY, UPDATE_S  # noqa: E402
from snake_gait.ros2_control import forward_step  # noqa: E402


@pytest.mark.launch_test
def generate_test_description():
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('sim.launch.py')),
        launch_arguments={'joy': 'false', 'rviz': 'false', 'ros2_control': 'true',
                          'ros2_control_stream': 'forward'}.items())
    return launch.LaunchDescription([sim, launch_testing.actions.ReadyToTest()])


class TestRos2ControlForwardLaunch(Ros2ControlCases, unittest.TestCase):

    STREAM, OTHER = FORWARD, TRAJECTORY

    def test_2_every_tick_reaches_sim_node_as_computed_and_in_time(self):
        self.assertTrue(self.deadman.is_set())
        with self.ros.lock:
            n0, m0 = len(self.gait), len(self.hw)
        time.sleep(4.0)
        with self.ros.lock:
            gait = [m for _t, m in self.gait[n0:]]
            hw = [m for _t, m in self.hw[m0:]]
        self.assertGreater(len(gait), 100)
        first = {}
        for m in hw:
            first.setdefault(tuple(m.position), m)
        # What gait_node sends: each tick, or (after a late one) the servo's step toward it
        # (snake_gait.ros2_control.forward_step).
        sent = [(list(gait[4].position), list(gait[4].velocity))]
        for g in gait[5:]:
            sent.append(forward_step(sent[-1][0], g.position, g.velocity,
                                     SERVO_MAX_SPEED_RAD_S, 1.0 / 50.0))
        delays, missing, paired_other = [], [], 0
        for k in range(1, len(sent) - 5):     # the ends may fall outside the window
            g, (position, velocity) = gait[4 + k], sent[k]
            h = first.get(tuple(position))
            if h is None:
                missing.append(k)
                continue
            # Velocities come through a second controller: DDS keeps no order between the
            # two topics, so an update can take a tick's positions with a neighbouring
            # tick's velocities (a loaded run saw one two ticks away). Velocities that no
            # tick within three of it sent are a defect.
            if list(h.velocity) != velocity:
                near = [v for _p, v in sent[max(0, k - 3):k + 4]]
                self.assertIn(list(h.velocity), near, (h, g))
                paired_other += 1
            delays.append(stamp_s(h) - stamp_s(g))
        self.assertLessEqual(paired_other, len(gait) // 5, f'{paired_other} of {len(gait)} '
                             "ticks went out with another tick's velocities")
        # Every tick, exactly as computed (a dropped one would be a missing position), but
        # for two kinds that are not lost by gait_node or by DDS:
        # - a tick that the next one overtook before any update took it: two ticks that
        #   reach controller_manager within one of its 10 ms update periods (a late tick,
        #   then one on time: a loaded run saw 3 of 200 so). Never two in a row, and few;
        # - the ticks of a controller_manager stall: while the gait streams, the hardware
        #   publishes at every update, so a gap of more than three update periods between
        #   its commands is a time its loop did not run (loaded runs saw 80-100 ms). A tick
        #   stamped in one, or one tick period before it, had no update to take it.
        stamps = [stamp_s(m) for m in hw]
        stalls = [(u - 1.0 / 50.0, v) for u, v in zip(stamps, stamps[1:])
                  if v - u > 3 * UPDATE_S]
        lost = [k for k in missing
                if not any(u <= stamp_s(gait[4 + k]) <= v for u, v in stalls)]
        spans = [(round(u, 3), round(v, 3)) for u, v in stalls]
        where = (f'ticks {lost} of {len(gait)} never reached (and {len(missing) - len(lost)} '
                 f'in controller_manager stalls {spans})')
        self.assertEqual([k for k in lost if k - 1 in lost], [], where)
        self.assertLessEqual(len(lost), len(gait) // 25, where)
        self.assertLess(sum(v - u for u, v in stalls), 1.0, where)
        # Stamped by the controller_manager's update, in time for sim_node to
        # follow it (it trusts stamps up to 0.25 s either side of its clock). With
        # ros2_control every node runs on the system clock (sim.launch.py); when they read
        # /clock (240 Hz) a CI run saw the update's stamp two clock ticks (8.3 ms) before the
        # gait's. Allowed: 50 ms before (a fifth of what sim_node trusts), and the median
        # not before the tick.
        delays.sort()
        self.assertGreater(delays[0], -0.05, delays[:5])
        self.assertGreaterEqual(delays[len(delays) // 2], -1e-6, delays[:5])
        self.assertLess(delays[len(delays) // 2], 0.1, delays[-5:])

    def test_3_switch_to_go_home_and_back_with_no_step_above_the_servo_speed(self):
        self.switch_to_go_home_and_back_with_no_step_above_the_servo_speed()


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
