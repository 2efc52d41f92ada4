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
robot.launch.py ros2_control:=true: driver_node behind a real controller_manager (issue 21).

The SSC-32 emulator on a pty as the servo board, joy and teleop off, gait/command from this
test. Checked: driver_node activates, the controllers come up, joint_commands come from the
hardware (TopicBasedSystem, not gait_node), the gait's joint_1_yaw reaches the wire (the
emulator's pulse follows the commanded angle through the calibration), and what the hardware
sends is the gait's target for its stamp (ros2_control_stream:=trajectory on the system clock:
gait_trajectory_controller samples the gait's segment at each update). At the end every
process exits 0 on SIGINT, with no traceback.
Skips with the reason where ROS or the bench's ros2_control layer is missing.
"""

import tempfile
import time
import unittest

from control_env import control_missing, controller_states, stream_errors
from control_env import switch_controllers
import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)
if control_missing():
    pytest.skip(control_missing(), allow_module_level=True)

from emulators import make_emulator, PtyPort  # noqa: E402, I100
import launch  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402

NS = '/snake'
PORT_DIR = tempfile.mkdtemp(prefix='snake_ptys_')
US_PER_RAD = 572.958        # the seed calibration (config/calibration/seed_robot.yaml)
LAG_S = 0.3                 # how far behind joint_commands the wire may be (test_robot_launch)
RIG = {}


@pytest.mark.launch_test
def generate_test_description():
    import yaml
    with open(ros_env.share_file('config', 'snake.yaml')) as f:
        params = yaml.safe_load(f)
    # A loaded machine: a patient reply timeout (as test_robot_launch.py).
    params['/**/driver_node'] = {'ros__parameters': {'reply_timeout_s': 0.5,
                                                     'query_rate_hz': 2.0}}
    params_file = f'{PORT_DIR}/params.yaml'
    with open(params_file, 'w') as f:
        yaml.safe_dump(params, f)
    emulator = make_emulator('ssc32')
    port = PtyPort(emulator, f'{PORT_DIR}/tty_ssc32')
    RIG['emulator'], RIG['port'] = emulator, port
    robot = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(ros_env.launch_file('robot.launch.py')),
        launch_arguments={'port': port.path, 'protocol': 'ssc32', 'joy': 'false',
                          'teleop': 'false', 'params_file': params_file,
                          'ros2_control': 'true', 'ros2_control_stream': 'trajectory'}.items())
    return launch.LaunchDescription([robot, launch_testing.actions.ReadyToTest()])


class TestRos2ControlRobotLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from sensor_msgs.msg import JointState
        cls.ros = ros_env.Listener('snake_ros2_control_robot_test')
        cls.hw = cls.ros.listen(JointState, f'{NS}/joint_commands')
        cls.gait_cmds = cls.ros.listen(JointState, f'{NS}/gait/joint_commands')
        cls.gait = cls.ros.node.create_publisher(JointState, f'{NS}/gait/command', 10)

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    def _drive(self, seconds, sample=None):
        from sensor_msgs.msg import JointState
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.gait.publish(JointState(name=['omega'], position=[2.0]))
            if sample:
                sample()
            time.sleep(0.1)

    def test_1_the_gait_reaches_the_wire_through_controller_manager(self):
        self.assertIs(self.ros.wait_for_nodes(
            NS, {'driver_node', 'gait_node', 'controller_manager'}), True)
        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline:
            states = controller_states()
            if states.get('gait_trajectory_controller') == 'active':
                break
            time.sleep(1.0)
        self.assertEqual(states.get('gait_trajectory_controller'), 'active', states)
        self.assertEqual(states.get('forward_position_controller'), 'inactive', states)
        self._drive(3.0)          # omega ramps up; the hardware sends the gait's targets
        pubs = self.ros.node.get_publishers_info_by_topic(f'{NS}/joint_commands')
        self.assertEqual([p.node_name for p in pubs], ['topic_based_ros2_control_snake'])
        taken = []

        def sample():
            taken.append((time.monotonic(),
                          (RIG['emulator'].position_us(0) - 1500.0) / US_PER_RAD))
        self._drive(4.0, sample=sample)
        time.sleep(LAG_S)         # the commands that followed the last samples
        seen = [w for _t, w in taken]
        self.assertGreater(max(seen) - min(seen), 0.2)     # the servo swings with the gait
        # The servo is where one of the commands within LAG_S of the sample puts it: earlier
        # ones (line, move time, load) or later ones (the driver's actuation chain sends each
        # frame the target for when it takes effect, up to its lead ahead: docs/driver.md).
        with self.ros.lock:
            commands = [(t, dict(zip(m.name, m.position))['joint_1_yaw']) for t, m in self.hw]
        errors = sorted(min(abs(wire - a) for t, a in commands if abs(t - now) <= LAG_S)
                        for now, wire in taken)
        self.assertGreater(len(errors), 20)
        self.assertLess(errors[len(errors) // 2], 0.02, errors[-5:])
        # What the hardware sent is the gait's target for the time it is stamped with: the
        # newest tick moved along its velocities (stream_error; 1 mrad is a 0.3 ms delay
        # at the swing's 3 rad/s; the segment also bends with the last two ticks' curvature,
        # a fraction of a mrad). The forward stream sends each tick as it is, about half
        # an update late (5 ms, 15 mrad): this is what the trajectory stream is for.
        with self.ros.lock:
            errors = stream_errors([m for _t, m in self.gait_cmds[-200:]],
                                   [m for _t, m in self.hw[-300:]])
        self.assertGreater(len(errors), 100)
        delays = sorted(abs(d) for d, _rms in errors)
        rms = sorted(r for _d, r in errors)
        self.assertLess(delays[len(delays) // 2], 0.002, delays[-5:])
        self.assertLess(rms[len(rms) // 2], 0.003, rms[-5:])

    def test_2_the_gait_pauses_while_its_controller_is_switched_out(self):
        from trajectory_msgs.msg import JointTrajectory
        cm = f'{NS}/controller_manager'
        segments = self.ros.listen(JointTrajectory,
                                   f'{NS}/gait_trajectory_controller/joint_trajectory')
        self._drive(1.0)
        self.assertTrue(segments)            # the gait streams while its controller is active
        switch_controllers(['gait_trajectory_controller'], ['joint_trajectory_controller'],
                           cm)
        self._drive(1.0)                     # gait_node polls controller_manager at 5 Hz
        with self.ros.lock:
            n0 = len(segments)
        self._drive(2.0)
        with self.ros.lock:
            self.assertEqual(len(segments), n0)   # paused, not streaming into the void
        switch_controllers(['joint_trajectory_controller'], ['gait_trajectory_controller'],
                           cm)
        self._drive(2.0)
        with self.ros.lock:
            self.assertGreater(len(segments), n0 + 20)   # and back


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)
