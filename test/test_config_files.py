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
The packaged parameter files hold only what differs from the code's defaults, and say why.

A value there that equals its field's default restates it (and drifts when the default
changes: 1.5708 for pi/2 did), a name that is no field of the node is a typo the node
would ignore, and a value that differs carries a comment with the reason.
"""

import pathlib

import pytest

from snake_common.fields import param_name, SHARED_PARAMETERS, specs
from snake_driver.node_settings import DriverSettings
from snake_gait.node_settings import GaitNodeSettings, TeleopNodeSettings
from snake_gait.params import GaitParams
from snake_gait.teleop import TeleopParams
from snake_seek.behaviour import SeekParams
from snake_seek.node_settings import SeekNodeSettings, TargetNodeSettings
from snake_sim.physics.params import SimNodeSettings, SimParams
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The settings dataclasses each node declares its parameters from (FieldParameters.declare).
NODES = {
    'gait_node': (GaitParams, GaitNodeSettings),
    'teleop_node': (TeleopParams, TeleopNodeSettings),
    'sim_node': (SimParams, SimNodeSettings),
    'driver_node': (DriverSettings,),
    'target_node': (TargetNodeSettings,),
    'seek_node': (SeekParams, SeekNodeSettings),
}
# ros2_controllers.yaml configures controller_manager and its controllers, not our nodes.
FILES = sorted(p for p in (ROOT / 'config').glob('*.yaml') if p.name != 'ros2_controllers.yaml')


def _defaults(classes):
    out = {}
    for cls in classes:
        for f, _ in specs(cls):
            out[param_name(f)] = list(f.default) if isinstance(f.default, tuple) else f.default
    return out


def _flat(values, prefix=''):
    # Dotted parameter groups (reconnect.min_backoff_s) are nested maps in YAML.
    for key, value in values.items():
        if isinstance(value, dict):
            yield from _flat(value, f'{prefix}{key}.')
        else:
            yield f'{prefix}{key}', value


def _sections(path):
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        return []
    return [(key, body['ros__parameters'] or {}) for key, body in data.items()
            if isinstance(body, dict) and 'ros__parameters' in body]


def _commented(lines, key):
    # The key's line carries a comment, or the comment line just above it does.
    leaf = key.rsplit('.', 1)[-1]
    for i, line in enumerate(lines):
        if line.strip().startswith(f'{leaf}:'):
            if '#' in line or (i and lines[i - 1].strip().startswith('#')):
                return True
    return False


def problems(path):
    """Return what is wrong with one parameter file, one line each."""
    lines = path.read_text().splitlines()
    out = []
    for section, values in _sections(path):
        node = section.rstrip('/').split('/')[-1]
        shared = section == '/**'
        if not shared and node not in NODES:
            out.append(f'{section}: no snake_robot node is called {node!r}')
            continue
        fields = _defaults(c for n, cs in NODES.items() for c in cs if shared or n == node)
        for key, value in _flat(values):
            if key not in fields or (shared and key not in SHARED_PARAMETERS):
                out.append(f'{section} {key}: names no parameter of {node}')
            elif value == fields[key] and not shared:
                out.append(f'{section} {key}: {value!r} restates the default: remove it')
            elif type(value) is not type(fields[key]):
                # ROS parameters are typed: 0 for a float parameter is refused at start-up.
                out.append(f'{section} {key}: {value!r} is {type(value).__name__}, the '
                           f'parameter {type(fields[key]).__name__}')
            elif not _commented(lines, key):
                out.append(f'{section} {key}: {value!r} differs from the default '
                           f'{fields[key]!r} without a comment saying why')
    return out


@pytest.mark.parametrize('path', FILES, ids=[p.name for p in FILES])
def test_a_packaged_parameter_file_holds_only_what_differs_from_the_defaults(path):
    assert problems(path) == []


def test_the_check_finds_a_restated_default_an_unknown_name_and_a_silent_change(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/gait_node:\n  ros__parameters:\n    rate_hz: 50.0\n'
                   '    joint_limit_rad: 1.5708\n    omgea: 1.0     # a typo\n'
                   '    alpha: 1\n'
                   '/**/driver_node:\n  ros__parameters:\n    reconnect:\n'
                   '      max_backoff_s: 9.0   # a slow USB hub\n')
    found = problems(bad)
    assert len(found) == 4, found
    assert 'rate_hz: 50.0 restates the default' in found[0]
    assert 'joint_limit_rad: 1.5708 differs from the default 1.57079' in found[1]
    assert 'omgea: names no parameter of gait_node' in found[2]
    assert 'alpha: 1 is int, the parameter float' in found[3]
