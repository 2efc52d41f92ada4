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
driver_node and sim_node read one settings object: what they declared, following every set.

Each builds its settings dataclass from the parameters it declared from that dataclass's
field metadata (snake_common.fields) and reads no parameter by name. A live set goes through
ParameterFlow: the whole new object is validated, a refused set keeps the old one.
"""

import pathlib
import re

import pytest
from snake_common.fields import param_name, specs

ROOT = pathlib.Path(__file__).resolve().parents[1]
NODES = ('snake_driver/driver_node.py', 'snake_sim/sim_node.py')


@pytest.mark.parametrize('path', NODES)
def test_the_node_reads_no_parameter_by_name(path):
    # get_parameter('x').value (or a helper around it) would bypass the validated object.
    text = (ROOT / path).read_text(encoding='utf-8')
    found = re.findall(r'get_parameters?\b|\._p\(', text)
    assert found == [], f'{path} reads parameters by name: {found}'


rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402, I100 (after the skip)


def _mismatches(node, obj, skip=()):
    """Return [(parameter, object's value, parameter's value)] where they differ."""
    out = []
    for f, _ in specs(type(obj)):
        if f.name in skip:
            continue
        value = getattr(obj, f.name)
        value = list(value) if isinstance(value, tuple) else value
        declared = node.get_parameter(param_name(f)).value
        if value != declared or type(value) is not type(declared):
            out.append((param_name(f), value, declared))
    return out


def _start(ros, make, cls, overrides):
    # Every override differs from its default: an object built from the defaults fails.
    by_name = {param_name(f): f for f, _ in specs(cls)}
    for name, value in overrides.items():
        if name in by_name:
            assert by_name[name].default != value, f'{name}: the default, proves nothing'
    return ros.add(make([Parameter(k, value=v) for k, v in overrides.items()]))


def _refused(node, params, words):
    result = node.set_parameters_atomically(params)
    assert not result.successful
    assert words in result.reason, result.reason


def test_driver_node_settings_are_its_parameters_and_follow_a_set(ros, tmp_path):
    from snake_driver.driver_node import DriverNode
    from snake_driver.node_settings import DriverSettings
    # autostart stays false (the default): unconfigured, the port is never opened.
    overrides = {'port': str(tmp_path / 'x'), 'baud': 57600,
                 'on_timeout': 'neutral', 'ease_speed_rad_s': 2.5, 'command_timeout_s': 1.5,
                 'reconnect.min_backoff_s': 0.25, 'maestro.set_multiple': False,
                 'diagnostics_rate_hz': 2.0, 'on_shutdown': 'release'}
    node = _start(ros, lambda p: DriverNode(context=ros.context, parameter_overrides=p),
                  DriverSettings, overrides)
    assert isinstance(node._settings, DriverSettings)
    assert _mismatches(node, node._settings) == []

    # Accepted: the object follows (every field, not only the ones set).
    assert node.set_parameters_atomically([
        Parameter('ease_speed_rad_s', value=3.0), Parameter('on_timeout', value='hold'),
        Parameter('shutdown_timeout_s', value=1.0)]).successful
    assert (node._settings.ease_speed_rad_s, node._settings.on_timeout,
            node._settings.shutdown_timeout_s) == (3.0, 'hold', 1.0)
    assert _mismatches(node, node._settings) == []

    # Refused, with the reason: neither the object nor any parameter of the set changes.
    before = node._settings
    _refused(node, [Parameter('ease_speed_rad_s', value=4.0),
                    Parameter('on_timeout', value='stop')],
             "on_timeout = 'stop' is not allowed")
    _refused(node, [Parameter('command_timeout_s', value=0.001)], 'at least 0.01 s')
    assert node._settings is before
    assert node.get_parameter('ease_speed_rad_s').value == 3.0
    assert _mismatches(node, node._settings) == []


def test_sim_node_settings_are_its_parameters_and_follow_a_set(ros):
    from snake_sim.physics.params import SimNodeSettings, SimParams
    from snake_sim.sim_node import SimNode
    overrides = {'scene': 'cans', 'camera_enabled': False, 'real_time': False,
                 'command_timeout_s': 1.5, 'state_rate_hz': 25.0, 'diagnostics_rate_hz': 2.0,
                 'command_extrapolation_s': 0.1, 'report_warmup_s': 3.0,
                 'lockstep_period_s': 0.01, 'n_segments': 5, 'segment_mass_kg': 0.3}
    node = _start(ros, lambda p: SimNode(context=ros.context, parameter_overrides=p),
                  SimNodeSettings, overrides)
    for name in ('n_segments', 'segment_mass_kg'):     # SimParams' fields, not the settings'
        assert getattr(SimParams(), name) != overrides[name]
    assert isinstance(node._settings, SimNodeSettings)
    assert _mismatches(node, node._settings) == []
    # The scene parameter is SimParams' objects.
    assert _mismatches(node, node.sim_params, skip=('objects',)) == []
    assert node.sim_params.objects == ('cans',)

    assert node.set_parameters_atomically([
        Parameter('state_rate_hz', value=40.0), Parameter('command_extrapolation_s', value=0.2),
        Parameter('real_time', value=True)]).successful
    assert (node._settings.state_rate_hz, node._settings.real_time) == (40.0, True)
    assert node._follower.extrapolation_s == 0.2     # applied where it is used
    assert _mismatches(node, node._settings) == []

    before = node._settings
    _refused(node, [Parameter('state_rate_hz', value=30.0),
                    Parameter('command_timeout_s', value=0.005)], 'at least 0.01 s')
    assert node._settings is before
    assert node.get_parameter('state_rate_hz').value == 40.0
    assert node._follower.extrapolation_s == 0.2
    assert _mismatches(node, node._settings) == []
