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
hil.launch.py as a user starts it (joy:=false teleop:=false): the robot launch on the sim.

The real robot.launch.py (driver_node, gait_node) against sim_node behind a pty, in order:
the driver activates on the simulated board; the gait, driven through gait/command, moves
the simulated snake (its odom, ground truth); the correction modes switched with `ros2
param set` run on that path (the gait keeps commanding, the snake keeps moving). At the
end launch_testing stops the launch with SIGINT: every process exits 0, no traceback.
"""

import math
import tempfile
import time
import unittest

import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)

import launch  # noqa: E402, I100
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402

NS = '/snake'
PORT = tempfile.mkdtemp(prefix='snake_hil_') + '/tty_sim'
CLI = ('--no-daemon', '--spin-time', '3')


@pytest.mark.launch_test
def generate_test_description():
    hil = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('hil.launch.py')),
        launch_arguments={'port': PORT, 'joy': 'false', 'teleop': 'false'}.items())
    return launch.LaunchDescription([hil, launch_testing.actions.ReadyToTest()])


def _gait_command(omega):
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = ['omega']
    msg.position = [float(omega)]
    return msg


class TestHilLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        cls.ros = ros_env.Listener('hil_launch_test')
        cls.odom = cls.ros.listen(Odometry, f'{NS}/odom')
        cls.diagnostics = cls.ros.listen(DiagnosticArray, '/diagnostics')
        from sensor_msgs.msg import JointState
        cls.gait = cls.ros.node.create_publisher(JointState, f'{NS}/gait/command', 10)

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    def _driver_status(self):
        for _t, arr in reversed(self.diagnostics[-50:]):
            for st in arr.status:
                if st.name == 'driver_node: servo link':
                    return {kv.key: kv.value for kv in st.values}
        return {}

    def _position(self):
        with self.ros.lock:
            p = self.odom[-1][1].pose.pose.position
        return p.x, p.y

    def _drive(self, seconds, omega=2.0):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.gait.publish(_gait_command(omega))
            time.sleep(0.1)

    def test_1_the_driver_activates_on_the_simulated_board(self):
        self.assertIs(self.ros.wait_for_nodes(NS, ['sim_node', 'driver_node', 'gait_node']),
                      True)
        self.assertTrue(self.ros.wait_for(
            lambda: self._driver_status().get('link') == 'up'
            and self._driver_status().get('lifecycle') == 'active', 60.0),
            self._driver_status())

    def test_2_the_gait_moves_the_simulated_snake_through_the_driver(self):
        self.assertTrue(self.ros.wait_for(lambda: len(self.odom) > 0, 30.0))
        x0, y0 = self._position()
        self._drive(8.0)
        x1, y1 = self._position()
        self.assertGreater(math.hypot(x1 - x0, y1 - y0), 0.05)

    def test_3_the_correction_modes_run_on_this_path(self):
        for mode in ('tuned', 'feedback', 'off'):
            r = ros_env.ros2('param', 'set', f'{NS}/gait_node', 'head_correction', mode,
                             *CLI, timeout=30.0, retries=3)
            self.assertIn('successful', r.stdout.lower(), r.stdout + r.stderr)
            x0, y0 = self._position()
            self._drive(3.0)
            x1, y1 = self._position()
            self.assertGreater(math.hypot(x1 - x0, y1 - y0), 0.02, mode)
            self.assertEqual(self._driver_status().get('link'), 'up', mode)


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
