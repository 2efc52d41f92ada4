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
teleop_node: sensor_msgs/Joy on `joy` -> sensor_msgs/JointState on `gait/command`.

A thin node around snake_gait.teleop.Teleop. It also switches gait_node's `gait` and
`head_correction` parameters through rclpy's AsyncParameterClient, never blocking a
callback. Parameters and behaviour: docs/teleop.md.
"""

import dataclasses

from rcl_interfaces.msg import ParameterType
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from sensor_msgs.msg import Joy

from snake_common.callback_guard import CallbackGuard
from snake_common.node_support import check_node, FieldParameters, ParameterFlow
from snake_common.node_support import run_node
from snake_gait.node_settings import TeleopNodeSettings
from snake_gait.teleop import Command
from snake_gait.teleop import next_in_cycle
from snake_gait.teleop import Teleop
from snake_gait.teleop import TeleopParams

# Repeated reports (a bad index in every Joy message at 20 Hz) are logged at most this often.
REPORT_THROTTLE_S = 2.0
# A parameter request gait_node has not answered within this time is abandoned.
PARAMETER_REQUEST_TIMEOUT_S = 2.0

_PARAM_NAMES = tuple(f.name for f in dataclasses.fields(TeleopParams))


class TeleopNode(Node):
    """Joystick teleop for the snake: Joy in, gait/command out, gait switches on gait_node."""

    def __init__(self, **kwargs):
        """Declare parameters, validate them (ValueError names the bad one), wire topics."""
        super().__init__('teleop_node', **kwargs)
        # Declared from the dataclasses' field metadata (snake_common.fields).
        self._fields = FieldParameters(self)
        self._fields.declare(TeleopParams)
        self._fields.declare(TeleopNodeSettings)
        # A ValueError here names the bad parameter; main() reports it and exits 1.
        params = TeleopParams.from_dict(self._fields.values(TeleopParams))
        self._core = Teleop(params)
        self._report_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_report_ns = {}
        self._pending = {}
        self._queued = {}

        self._settings = TeleopNodeSettings(**self._fields.values(TeleopNodeSettings))
        gait_node = check_node('gait_node', self._settings.gait_node)
        self._gait_node_name = gait_node
        self._param_client = AsyncParameterClient(self, gait_node)
        self._publisher = self.create_publisher(JointState, 'gait/command', 10)
        guard = self._guard = CallbackGuard(self.get_logger())   # no callback kills the node
        self._subscription = self.create_subscription(Joy, 'joy', guard.wrap(self._on_joy, 'joy'),
                                                      10)
        self._timer = self.create_timer(1.0 / params.publish_rate_hz,
                                        guard.wrap(self._on_tick, 'tick'))
        ParameterFlow(self, self._fields, self._candidate, self._apply_parameters)
        self.get_logger().info(
            f'teleop ready: deadman button {params.enable_button} '
            f'(required: {params.require_enable_button}), omega axis {params.axis_omega} '
            f'x {params.scale_omega_rad_s:g} rad/s, gamma axis {params.axis_gamma} '
            f'x {params.scale_gamma_rad:g} rad, alpha {params.alpha_initial_rad:g} rad; gait '
            f'switches go to {gait_node}')

    # -- parameters -------------------------------------------------------------------------

    def _candidate(self, given):
        values = self._fields.values(TeleopParams, given)
        # alpha_initial_rad only matters at start-up: a live change of the alpha limits must
        # not be refused because of it.
        values['alpha_initial_rad'] = min(
            max(values['alpha_initial_rad'], values['alpha_min_rad']),
            max(values['alpha_min_rad'], values['alpha_max_rad']))
        settings = TeleopNodeSettings(**self._fields.values(TeleopNodeSettings, given))
        check_node('gait_node', settings.gait_node)
        return TeleopParams.from_dict(values), settings

    def _apply_parameters(self, built, names):
        params, self._settings = built
        if names & set(_PARAM_NAMES):
            self._core.set_params(params)

    # -- callbacks --------------------------------------------------------------------------

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_joy(self, msg):
        out = self._core.on_joy(list(msg.axes), list(msg.buttons), self._now_s())
        self._handle(out)
        if out.cycle_gait:
            self._request_cycle('gait', self._core.params.gait_cycle)
        if out.cycle_head_correction:
            self._request_cycle('head_correction', self._core.params.head_correction_cycle)

    def _on_tick(self):
        self._handle(self._core.on_tick(self._now_s()))
        self._expire_requests()

    def _handle(self, out):
        for problem in out.problems:
            self._report(problem.key, problem.level, problem.message)
        if out.command is not None:
            self._publish(out.command)

    def _publish(self, command):
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = list(Command.NAMES)
        msg.position = [float(v) for v in command.values()]
        self._publisher.publish(msg)

    def _report(self, key, level, message):
        # Throttled on a steady clock: this is about the reader's screen, not robot time,
        # and a paused simulation clock must not silence the reports.
        now_ns = self._report_clock.now().nanoseconds
        last_ns = self._last_report_ns.get(key)
        if last_ns is not None and now_ns - last_ns < REPORT_THROTTLE_S * 1e9:
            return
        self._last_report_ns[key] = now_ns
        # Two call sites: rclpy keys a logging call site to one severity.
        if level == 'error':
            self.get_logger().error(message)
        else:
            self.get_logger().warning(message)

    # -- gait_node parameters ---------------------------------------------------------------

    def _request_cycle(self, name, cycle):
        """Read gait_node's parameter `name`, then set it to the next entry of cycle."""
        if name in self._pending:
            # Pressed again before gait_node answered: one more step once it has.
            self._queued[name] = min(self._queued.get(name, 0) + 1, len(cycle))
            return
        if not self._param_client.services_are_ready():
            self._report(f'service:{name}', 'warn',
                         f'cannot change {name}: the parameter services of '
                         f'{self._resolved_gait_node()} are not available (is gait_node '
                         'running, in this namespace?)')
            return
        future = self._param_client.get_parameters([name])
        self._pending[name] = (future, self._now_s())
        future.add_done_callback(self._guard.wrap(lambda f: self._on_got(name, cycle, f),
                                                  f'get {name}'))

    def _on_got(self, name, cycle, future):
        if future.cancelled():
            return
        response = future.result() if future.exception() is None else None
        values = getattr(response, 'values', None)
        if not values or values[0].type != ParameterType.PARAMETER_STRING:
            self._pending.pop(name, None)
            self._queued.pop(name, None)
            self._report(f'get:{name}', 'warn',
                         f'cannot change {name}: {self._resolved_gait_node()} has no string '
                         f'parameter {name!r} (or the request failed: {future.exception()})')
            return
        current = values[0].string_value
        wanted = next_in_cycle(current, cycle)
        set_future = self._param_client.set_parameters(
            [Parameter(name, Parameter.Type.STRING, wanted)])
        self._pending[name] = (set_future, self._now_s())
        set_future.add_done_callback(self._guard.wrap(
            lambda f: self._on_set(name, cycle, current, wanted, f), f'set {name}'))

    def _on_set(self, name, cycle, current, wanted, future):
        if future.cancelled():
            return
        self._pending.pop(name, None)
        response = future.result() if future.exception() is None else None
        results = getattr(response, 'results', None)
        if results and results[0].successful:
            self.get_logger().info(f'{self._resolved_gait_node()} {name}: {current} -> {wanted}')
            if self._queued.get(name, 0) > 0:
                self._queued[name] -= 1
                self._request_cycle(name, cycle)
            return
        self._queued.pop(name, None)
        reason = results[0].reason if results else f'request failed: {future.exception()}'
        self._report(f'set:{name}', 'warn',
                     f'{self._resolved_gait_node()} refused {name} = {wanted!r}: {reason}')

    def _expire_requests(self):
        now_s = self._now_s()
        for name, (future, sent_s) in list(self._pending.items()):
            # Done requests are cleared by their own callbacks, soon after; one still here
            # much later lost its callback and must not block the button for good.
            if future.done():
                if now_s - sent_s > 2.0 * PARAMETER_REQUEST_TIMEOUT_S:
                    self._pending.pop(name, None)
                continue
            if now_s - sent_s > PARAMETER_REQUEST_TIMEOUT_S or now_s < sent_s:
                future.cancel()
                self._pending.pop(name, None)
                self._queued.pop(name, None)
                self._report(f'timeout:{name}', 'warn',
                             f'{self._resolved_gait_node()} did not answer a {name} request '
                             f'within {PARAMETER_REQUEST_TIMEOUT_S:g} s')

    def _resolved_gait_node(self):
        name = self._gait_node_name
        if name.startswith('/'):
            return name
        namespace = self.get_namespace().rstrip('/')
        return f'{namespace}/{name}'


def main(args=None):
    """Run teleop_node until Ctrl-C or shutdown; returns 1 on a bad parameter."""
    return run_node(TeleopNode, 'teleop_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
