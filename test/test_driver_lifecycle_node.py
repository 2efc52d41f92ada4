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
driver_node's lifecycle, in-process with real rclpy, against an SSC-32 emulator on a pty.

autostart false: nothing is opened until configure; configure opens the port (the servos
hold neutral) but joint_commands do not move them; activate forwards joint_commands;
deactivate eases to neutral and ignores them; cleanup closes the port. Through the
lifecycle services (what `ros2 lifecycle set` calls), as robot.launch.py does.
"""

import gc

import pytest

rclpy = pytest.importorskip('rclpy')  # skip cleanly where rclpy is not installed
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from lifecycle_msgs.msg import State, Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from snake_driver.driver_node import DriverNode  # noqa: E402

US_PER_RAD = 572.958


@pytest.fixture(autouse=True)
def _collect_garbage():
    """
    Free what the nodes leave to the garbage collector here, in this process.

    Collected instead in a process forked later (flake8's worker pool in test_flake8.py),
    rcl handles segfault the child and hang the pool.
    """
    yield
    gc.collect()


def _command(value):
    msg = JointState()
    msg.name = ['joint_1_yaw']
    msg.position = [value]
    return msg


def _call(ros, client, request):
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(request)
    assert ros.spin_until(future.done, 10.0)
    return future.result()


def _transition(ros, client, transition_id):
    return _call(ros, client, ChangeState.Request(
        transition=Transition(id=transition_id))).success


def test_lifecycle_through_its_services(ros, ssc32):
    emu, port = ssc32
    diags = ros.listen(DiagnosticArray, '/diagnostics')
    params = {'port': port.path, 'autostart': False, 'diagnostics_rate_hz': 10.0,
              'ease_speed_rad_s': 3.0, 'reply_timeout_s': 0.05, 'command_timeout_s': 0.0}
    node = ros.add(DriverNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    change = ros.probe.create_client(ChangeState, '/driver_node/change_state')
    get = ros.probe.create_client(GetState, '/driver_node/get_state')
    pub = ros.publisher(JointState, 'joint_commands')

    def state():
        return _call(ros, get, GetState.Request()).current_state.id

    assert state() == State.PRIMARY_STATE_UNCONFIGURED
    ros.spin_for(0.3)
    assert port.rx_log == []            # unconfigured: the port is not even opened

    assert _transition(ros, change, Transition.TRANSITION_CONFIGURE)
    assert state() == State.PRIMARY_STATE_INACTIVE
    assert ros.spin_until(lambda: diags and diags[-1].status[0].message.startswith(
        'link up; inactive'), 5.0)
    st = diags[-1].status[0]
    assert st.name == 'driver_node: servo link' and st.hardware_id.startswith('ssc32@')
    assert emu.position_us(0) == 1500.0          # configured: holding neutral
    assert ros.wait_for_subscribers(pub)
    pub.publish(_command(0.3))
    ros.spin_for(0.5)
    assert emu.position_us(0) == 1500.0          # inactive: joint_commands ignored

    assert _transition(ros, change, Transition.TRANSITION_ACTIVATE)
    assert state() == State.PRIMARY_STATE_ACTIVE
    target = round(1500 + US_PER_RAD * 0.3)
    pub.publish(_command(0.3))
    assert ros.spin_until(lambda: emu.position_us(0) == target, 5.0)

    assert _transition(ros, change, Transition.TRANSITION_DEACTIVATE)
    assert ros.spin_until(lambda: emu.position_us(0) == 1500.0, 5.0)   # eased back
    pub.publish(_command(-0.3))
    ros.spin_for(0.5)
    assert emu.position_us(0) == 1500.0

    assert _transition(ros, change, Transition.TRANSITION_CLEANUP)
    assert state() == State.PRIMARY_STATE_UNCONFIGURED
    sent = len(port.rx_log)
    ros.spin_for(0.5)
    assert len(port.rx_log) == sent              # port closed: nothing more on the wire
    # Configure again: the port opens again and activate drives it.
    assert _transition(ros, change, Transition.TRANSITION_CONFIGURE)
    assert _transition(ros, change, Transition.TRANSITION_ACTIVATE)
    pub.publish(_command(0.3))
    assert ros.spin_until(lambda: emu.position_us(0) == target, 5.0)
    assert node.trigger_shutdown() is not None


def test_a_bad_calibration_is_refused_at_start_even_without_autostart(tmp_path):
    # One fatal error when the node starts, not a failed configure later.
    from snake_driver.driver_node import ConfigError
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ConfigError, match='missing.yaml'):
            DriverNode(context=ctx, parameter_overrides=[
                Parameter('autostart', value=False),
                Parameter('calibration_file', value=str(tmp_path / 'missing.yaml'))])
    finally:
        rclpy.shutdown(context=ctx)


def test_configure_failure_stays_unconfigured(ros, tmp_path):
    # The calibration was fine at start and is gone by configure (the file was moved).
    from snake_driver.calibration import default_calibration_path
    from snake_driver.node_settings import DEFAULT_CALIBRATIONS
    path = tmp_path / 'calibration.yaml'
    path.write_text(open(default_calibration_path(DEFAULT_CALIBRATIONS['ssc32'])).read())
    ros.add(DriverNode(context=ros.context, parameter_overrides=[
        Parameter('autostart', value=False), Parameter('calibration_file', value=str(path))]))
    path.unlink()
    change = ros.probe.create_client(ChangeState, '/driver_node/change_state')
    get = ros.probe.create_client(GetState, '/driver_node/get_state')
    assert not _transition(ros, change, Transition.TRANSITION_CONFIGURE)
    assert _call(ros, get, GetState.Request()).current_state.id == \
        State.PRIMARY_STATE_UNCONFIGURED


def test_a_bare_ros2_run_leaves_the_servos_alone_until_asked(ssc32, tmp_path):
    # `ros2 run snake_robot driver_node` is this process: without autostart nothing is
    # opened or sent; with autostart:=true it drives the servos (neutral first) at once.
    from node_process import run_until
    emu, port = ssc32
    rc, out, running = run_until('snake_driver.driver_node', ['-p', f'port:={port.path}'],
                                 tmp_path / 'bare.txt', 'unconfigured, port closed',
                                 then_s=1.0)
    assert running and rc == 0, out
    assert 'ros2 lifecycle set /driver_node configure' in out
    assert port.rx_log == []
    rc, out, running = run_until('snake_driver.driver_node',
                                 ['-p', f'port:={port.path}', '-p', 'autostart:=true'],
                                 tmp_path / 'auto.txt', 'active: forwarding joint_commands',
                                 then_s=0.5)
    assert running and rc == 0, out
    assert port.rx_log and emu.position_us(0) == 1500.0
