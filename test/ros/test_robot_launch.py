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
robot.launch.py against the pty emulator of each protocol: one launch, four snakes.

Each include runs under the protocol's name as namespace, with port:= the emulator's pty,
protocol:=, the protocol's default calibration (calibration_file empty; the LSC's ports
and the LX-16A's IDs count from 1), lsc with baud:=9600. Checked: each driver_node
configured and activated itself (autostart, lifecycle active); gait/command makes gait_node's
joint_commands reach the wire (the emulator's servo follows the commanded angle through
the calibration); /diagnostics has each driver's status with hardware_id and baud;
`ros2 lifecycle set ... deactivate` eases the servos to neutral while the gait runs on;
the SIGINT that ends the launch eases every snake to neutral and every process exits 0.
"""

import math
import tempfile
import time
import unittest

import pytest
import ros_env

if ros_env.ros_missing():
    pytest.skip(ros_env.ros_missing(), allow_module_level=True)

from emulators import make_emulator, PtyPort  # noqa: E402, I100
import launch  # noqa: E402
from launch.actions import GroupAction, IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing  # noqa: E402
import launch_testing.actions  # noqa: E402

# protocol: (emulator options, launch arguments, joint_1_yaw's channel, us per rad)
SNAKES = {
    'ssc32': ({}, {}, 0, 572.958),
    'maestro': ({}, {}, 0, 572.958),
    'lsc': ({}, {'baud': '9600'}, 1, 572.958),
    'lx16a': ({'ids': tuple(range(1, 17))}, {}, 1, 477.465),
}
# ros2 CLI calls discover the graph themselves (a fresh daemon can miss nodes at first).
CLI = ('--no-daemon', '--spin-time', '3')
PORT_DIR = tempfile.mkdtemp(prefix='snake_ptys_')
RIGS = {}
# The emulators answer from threads of this test process, which also runs the launch
# service and the listener: on a loaded 2-core machine a reply can take longer than the
# driver's default 0.1 s, and three late ones in a row read as a lost link. The params
# file is config/snake.yaml plus a patient reply_timeout_s (a slow real USB adapter's).
DRIVER_TEST_PARAMS = {'reply_timeout_s': 0.5, 'query_rate_hz': 2.0}
# How far behind joint_commands the wire may be, s.
LAG_S = 0.3


def _params_file():
    import yaml
    with open(ros_env.share_file('config', 'snake.yaml')) as f:
        params = yaml.safe_load(f)
    params['/**/driver_node'] = {'ros__parameters': DRIVER_TEST_PARAMS}
    path = f'{PORT_DIR}/params.yaml'
    with open(path, 'w') as f:
        yaml.safe_dump(params, f)
    return path


@pytest.mark.launch_test
def generate_test_description():
    actions = []
    params_file = _params_file()
    for protocol, (emu_options, arguments, _ch, _scale) in SNAKES.items():
        emulator = make_emulator(protocol, **emu_options)
        port = PtyPort(emulator, f'{PORT_DIR}/tty_{protocol}')
        RIGS[protocol] = (emulator, port)
        args = {'namespace': protocol, 'port': port.path, 'protocol': protocol,
                'joy': 'false', 'teleop': 'false', 'params_file': params_file, **arguments}
        # Scoped: one include's arguments (baud) must not leak into the next.
        actions.append(GroupAction([IncludeLaunchDescription(
            PythonLaunchDescriptionSource(ros_env.launch_file('robot.launch.py')),
            launch_arguments=args.items())], scoped=True, forwarding=False))
    return launch.LaunchDescription(actions + [launch_testing.actions.ReadyToTest()])


def _gait_command(omega):
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = ['omega']
    msg.position = [float(omega)]
    return msg


class TestRobotLaunch(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        cls.ros = ros_env.Listener('robot_launch_test')
        cls.commands = {p: cls.ros.listen(JointState, f'/{p}/joint_commands') for p in SNAKES}
        cls.gait = {p: cls.ros.node.create_publisher(JointState, f'/{p}/gait/command', 10)
                    for p in SNAKES}
        cls.diagnostics = cls.ros.listen(DiagnosticArray, '/diagnostics')
        cls.clients = {}

    @classmethod
    def tearDownClass(cls):
        cls.ros.close()

    def _state(self, protocol):
        from lifecycle_msgs.srv import GetState
        if protocol not in self.clients:
            self.clients[protocol] = self.ros.node.create_client(
                GetState, f'/{protocol}/driver_node/get_state')
        client = self.clients[protocol]
        self.assertTrue(client.wait_for_service(timeout_sec=30.0), protocol)
        # Fast DDS can drop the response to a client it has only just matched ("failed to
        # send response (timeout)" on the server): ask again.
        for _attempt in range(5):
            future = client.call_async(GetState.Request())
            if self.ros.wait_for(future.done, 4.0):
                return future.result().current_state.label
            client.remove_pending_request(future)
        self.fail(f'{protocol}: no answer from driver_node/get_state')

    def _lifecycle_set(self, node, transition, goal):
        """`ros2 lifecycle set node transition`, then wait until the node is in goal."""
        import subprocess
        for _attempt in range(3):
            try:
                r = ros_env.ros2('lifecycle', 'set', f'/{node}/driver_node', transition, *CLI,
                                 timeout=30.0, check=False)
            except subprocess.TimeoutExpired:   # its response lost (see _state): state says
                break
            # A CLI that has not discovered the node yet sends nothing: ask again.
            if 'Node not found' not in r.stdout + r.stderr:
                break
        else:
            self.fail(f'ros2 lifecycle set: /{node}/driver_node not found (3 tries)')
        deadline = time.monotonic() + 10.0
        while self._state(node) != goal and time.monotonic() < deadline:
            time.sleep(0.2)
        self.assertEqual(self._state(node), goal)

    def _wire_angle(self, protocol):
        emulator = RIGS[protocol][0]
        _o, _a, channel, scale = SNAKES[protocol]
        return (emulator.position_us(channel) - 1500.0) / scale

    def _commanded(self, protocol):
        with self.ros.lock:
            msg = self.commands[protocol][-1][1]
        return dict(zip(msg.name, msg.position))['joint_1_yaw']

    def _drive(self, seconds, omega=2.0, sample=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for pub in self.gait.values():
                pub.publish(_gait_command(omega))
            if sample:
                sample()
            time.sleep(0.1)

    def test_1_launch_activates_every_driver(self):
        for protocol in SNAKES:
            self.assertTrue(self.ros.wait_for(lambda: len(self.commands[protocol]) > 10,
                                              60.0), protocol)
            deadline = time.monotonic() + 30.0
            while self._state(protocol) != 'active' and time.monotonic() < deadline:
                time.sleep(0.5)
            self.assertEqual(self._state(protocol), 'active', protocol)

    def test_2_joint_commands_reach_the_wire(self):
        taken = {p: [] for p in SNAKES}

        def sample():
            now = time.monotonic()
            for p in SNAKES:
                taken[p].append((now, self._wire_angle(p)))
        self._drive(2.0)          # omega ramps up
        self._drive(4.0, sample=sample)
        time.sleep(LAG_S)         # the commands that followed the last samples
        for p in SNAKES:
            seen = [w for _t, w in taken[p]]
            swing = max(seen) - min(seen)
            self.assertGreater(swing, 0.3, f'{p}: the servo did not follow the gait')
            # The servo is where one of the commands within LAG_S of the sample puts it:
            # earlier ones (the line, the move time and a loaded machine delay it; LSC at
            # 9600 baud sends 17.5 frames/s) or later ones (the driver's actuation chain
            # sends each frame the target for when it takes effect, up to its lead ahead:
            # docs/driver.md).
            with self.ros.lock:
                commands = [(t, dict(zip(m.name, m.position))['joint_1_yaw'])
                            for t, m in self.commands[p]]
            errors = sorted(min(abs(wire - a) for t, a in commands if abs(t - now) <= LAG_S)
                            for now, wire in taken[p])
            median = errors[len(errors) // 2]
            self.assertLess(median, 0.03, f'{p}: wire vs joint_commands, rad')

    def test_3_diagnostics_of_every_driver(self):
        from diagnostic_msgs.msg import DiagnosticStatus

        def statuses():
            out = {}
            for _t, arr in self.diagnostics[-50:]:
                for st in arr.status:
                    if st.name == 'driver_node: servo link':
                        out[st.hardware_id.split('@')[0]] = st
            return out
        self.assertTrue(self.ros.wait_for(lambda: set(statuses()) == set(SNAKES), 10.0),
                        list(statuses()))
        for protocol, st in statuses().items():
            values = {kv.key: kv.value for kv in st.values}
            self.assertEqual(st.hardware_id, f'{protocol}@{RIGS[protocol][1].path}')
            self.assertEqual(values['link'], 'up', protocol)
            self.assertIn(st.level, (DiagnosticStatus.OK, DiagnosticStatus.WARN))
            self.assertEqual(values['lifecycle'], 'active')
            self.assertEqual(values['baud'], '9600' if protocol == 'lsc' else '115200')

    def test_4_ros2_lifecycle_deactivate_eases_to_neutral(self):
        self._drive(1.0)
        self._lifecycle_set('ssc32', 'deactivate', 'inactive')
        self._drive(2.5)          # the gait still runs: the inactive driver ignores it
        self.assertAlmostEqual(self._wire_angle('ssc32'), 0.0, delta=0.01)
        self.assertGreater(abs(self._commanded('ssc32')), 0.0)
        import subprocess
        try:
            # retries: a CLI without the daemon may not have discovered the node yet
            r = ros_env.ros2('lifecycle', 'get', '/ssc32/driver_node', *CLI, timeout=30.0,
                             retries=4)
            self.assertIn('inactive', r.stdout)
        except subprocess.TimeoutExpired:   # a lost service response, as in _state
            pass
        self._lifecycle_set('ssc32', 'activate', 'active')
        self._drive(1.5)
        self.assertGreater(abs(self._wire_angle('ssc32')), 0.0)


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):

    def test_every_process_exits_0_without_a_traceback(self, proc_info, proc_output):
        ros_env.assert_clean_exit(proc_info, proc_output, self)

    def test_sigint_eased_every_snake_to_neutral(self):
        for protocol, (emulator, port) in RIGS.items():
            channel = SNAKES[protocol][2]
            self.assertTrue(math.isclose(emulator.position_us(channel), 1500.0, abs_tol=1.0),
                            f'{protocol}: {emulator.position_us(channel)} us')
            port.close()
