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
sim.launch.py seek:=true ros2_control:=true: the seek task, a correction mode and rosbag.

Issue 21's "the seek task, the correction modes and rosbag work the same way" through
controller_manager (the default, trajectory stream; TopicBasedSystem the only publisher of
joint_commands): seek/enable starts the approach, gamma steers left toward the can and the
body moves; head_correction set live to feedback (`ros2 param set`) runs on the stream (the
correction term on gait/state moves); `ros2 bag record` of joint_commands records what the
hardware sent. At the end launch_testing stops the launch with SIGINT: every process exits
0 and prints no traceback.
"""

import math
import os
import tempfile
import time
import unittest

from control_env import control_missing, wait_for_controller_states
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

NS = '/snake'
BAG_DIR = tempfile.mkdtemp(prefix='snake_ros2_control_seek_')


@pytest.mark.launch_test
def generate_test_description():
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('sim.launch.py')),
        launch_arguments={'seek': 'true', 'ros2_control': 'true', 'joy': 'false',
                          'rviz': 'false'}.items())
    return launch.LaunchDescription([sim, launch_testing.actions.ReadyToTest()])


class TestRos2ControlSeekLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_srvs.srv import SetBool
        cls.ros = ros_env.Listener('snake_ros2_control_seek_test')
        qos = ros_env.best_effort(5000)
        cls.hw = cls.ros.listen(JointState, f'{NS}/joint_commands', qos)
        cls.commands = cls.ros.listen(JointState, f'{NS}/gait/command')
        cls.gait_state = cls.ros.listen(JointState, f'{NS}/gait/state', qos)
        cls.body = cls.ros.listen(Odometry, f'{NS}/body/odom')
        cls.client = cls.ros.node.create_client(SetBool, f'{NS}/seek/enable')

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    def _enable(self, on):
        """Call seek/enable as `ros2 service call` would; return the response."""
        from std_srvs.srv import SetBool
        return self.ros.call(self.client, SetBool.Request(data=on), 'seek/enable')

    def _state(self, key):
        # No lock: wait_for holds it while it calls a predicate (a list read is atomic).
        got = list(self.gait_state)
        return dict(zip(got[-1][1].name, got[-1][1].position))[key] if got else None

    def test_1_the_nodes_and_controllers_come_up(self):
        self.assertIs(self.ros.wait_for_nodes(
            NS, {'sim_node', 'gait_node', 'controller_manager', 'target_node', 'seek_node'}),
            True)
        want = {'joint_state_broadcaster': 'active', 'gait_trajectory_controller': 'active'}
        self.assertEqual(wait_for_controller_states(want), want)
        self.assertTrue(self.ros.wait_for(lambda: self.hw and self.body, 30.0))
        pubs = self.ros.node.get_publishers_info_by_topic(f'{NS}/joint_commands')
        self.assertEqual([p.node_name for p in pubs], ['topic_based_ros2_control_snake'], pubs)

    def test_2_the_seek_steers_and_drives_through_controller_manager_and_a_bag_records_it(
            self):
        bag = os.path.join(BAG_DIR, 'seek')
        recorder = ros_env.start('ros2', 'bag', 'record', '-o', bag,
                                 f'{NS}/joint_commands', log_path=bag + '.log')
        time.sleep(2.0)
        with self.ros.lock:
            start = self.body[-1][1].pose.pose.position
        r = self._enable(True)
        self.assertTrue(r.success)
        self.assertTrue(self.ros.wait_for(lambda: len(self.commands) > 20, 20.0))
        # Steering left, toward the can (about 20 deg left), as test_seek_launch.py checks
        # on the direct path.
        self.ros.wait_for_left_steering(self.commands)
        time.sleep(4.0)
        with self.ros.lock:
            end = self.body[-1][1].pose.pose.position
            swing = max(abs(v) for _t, m in self.hw[-100:] for v in m.position)
        self.assertGreater(swing, 0.2)     # the hardware sends the gait's wave
        self.assertGreater(math.hypot(end.x - start.x, end.y - start.y), 0.2)
        rc, out = ros_env.stop(recorder)
        self.assertEqual(rc, 0, out)
        info = ros_env.ros2('bag', 'info', bag).stdout
        self.assertIn(f'{NS}/joint_commands', info)
        count = int(info.split('Count:')[1].split()[0])
        self.assertGreater(count, 200)   # the hardware's 100 Hz for about 8 s, some skipped

    def test_3_a_correction_mode_set_live_runs_on_the_stream(self):
        # config/snake.yaml launches it tuned: off, then feedback, set live as a user would.
        def term():
            got = list(self.gait_state)[-10:]
            return [dict(zip(m.name, m.position))['correction'] for _t, m in got]
        ros_env.ros2('param', 'set', f'{NS}/gait_node', 'head_correction', 'off',
                     timeout=30.0, retries=2)
        off = self.ros.wait_for(lambda: max(map(abs, term()), default=1.0) == 0.0, 15.0)
        self.assertTrue(off, term())
        ros_env.ros2('param', 'set', f'{NS}/gait_node', 'head_correction', 'feedback',
                     timeout=30.0, retries=2)
        # The feedback mode's term at the head joint moves with the wave (the gait is on:
        # the seek still approaches).
        moving = self.ros.wait_for(lambda: max(map(abs, term()), default=0.0) > 1e-3, 15.0)
        with self.ros.lock:
            self.assertTrue(moving, term())
            n = len(self.hw)
        time.sleep(1.0)
        with self.ros.lock:
            self.assertGreater(len(self.hw) - n, 50)   # the stream goes on
        r = self._enable(False)
        self.assertEqual(r.message, 'seek disabled')


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
