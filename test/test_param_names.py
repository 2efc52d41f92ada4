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
Old names (snake_common.renamed) are refused, each with an error that names the new one.

Every path: a joy config's keys (TeleopParams.from_dict), a ROS parameter given in a params
file or with -p (parameter_overrides here; a real process for the file), an old CLI flag,
an old calibration key. Nothing maps or converts an old name.
"""

import gc

from node_process import run_until
import pytest

from snake_common.renamed import RENAMED, renamed_message
from snake_gait.teleop import TeleopParams


@pytest.fixture(autouse=True)
def _collect_garbage():
    """Free the nodes' rcl handles in this process (see test_driver_lifecycle_node.py)."""
    yield
    gc.collect()


def test_every_new_name_in_the_table_exists():
    # A table entry whose new name is not a parameter, key or flag any more would send the
    # user to a name that fails too.
    from snake_common.fields import param_name, specs
    from snake_driver.calibration import JOINT_KEYS
    from snake_sim.cli.replay import build_parser as replay_parser
    from snake_description.cli import build_parser as urdf_parser
    from snake_seek.pick import build_parser as pick_parser
    from snake_sim.cli.sim import build_parser as sim_parser
    from test_config_files import NODES
    flags = {flag for parser in (sim_parser(), replay_parser(), pick_parser(), urdf_parser())
             for flag in parser._option_string_actions}
    names = {param_name(f) for classes in NODES.values() for c in classes
             for f, _ in specs(c)} | set(JOINT_KEYS)
    for old, new in RENAMED.items():
        new = new.split(' ')[0]
        assert new in (flags if old.startswith('--') else names), (old, new)
        assert old not in flags | names, f'{old} is still in use'


def test_teleop_params_old_names_from_a_dict_name_the_new_one():
    with pytest.raises(ValueError, match='scale_omega was renamed: use scale_omega_rad_s'):
        TeleopParams.from_dict({'scale_omega': 1.5})


# -- ROS parameters -----------------------------------------------------------------------

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402, I100 (after the skip)


@pytest.mark.parametrize('node, old, value', [
    ('gait', 'g', 2.0), ('gait', 'command_timeout', 0.25), ('teleop', 'scale_omega', 1.25),
    ('sim', 'command_timeout', 0.75), ('driver', 'diagnostics_period', 0.5),
    ('driver', 'reconnect.min_backoff', 0.25)])
def test_a_node_given_an_old_name_refuses_to_start_naming_the_new_one(
        ros, tmp_path, node, old, value):
    from snake_driver.driver_node import DriverNode
    from snake_gait.gait_node import GaitNode
    from snake_gait.teleop_node import TeleopNode
    from snake_sim.sim_node import SimNode
    cls, extra = {'gait': (GaitNode, {}), 'teleop': (TeleopNode, {}),
                  'sim': (SimNode, {'scene': 'flat', 'camera_enabled': False,
                                    'real_time': False}),
                  'driver': (DriverNode, {'autostart': False,
                                          'port': str(tmp_path / 'x')})}[node]
    params = [Parameter(k, value=v) for k, v in {**extra, old: value}.items()]
    with pytest.raises(ValueError) as e:
        cls(context=ros.context, parameter_overrides=params)
    assert str(e.value) == renamed_message(old, 'parameter ')
    assert RENAMED[old] in str(e.value)


def test_old_names_in_a_params_file_stop_gait_node_with_one_line(tmp_path):
    params = tmp_path / 'old.yaml'
    params.write_text('/**/gait_node:\n  ros__parameters:\n    g: 1.2\n')
    rc, out, _running = run_until('snake_gait.gait_node', ['--params-file', str(params)],
                                  tmp_path / 'out.txt', 'never printed')
    assert rc == 1, out
    assert 'parameter g was renamed: use correction_gain' in out, out
    assert 'Traceback' not in out, out


# -- CLI flags and calibration keys ---------------------------------------------------------

@pytest.mark.parametrize('argv, flag, new', [
    (['--alpha', '20', '--no-camera'], '--alpha', '--alpha-deg'),
    (['--duration=5', '--no-camera'], '--duration', '--duration-s')])
def test_an_old_cli_flag_is_a_usage_error_naming_the_new_one(capsys, argv, flag, new):
    from snake_sim.cli import sim as cli
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert f'snake-sim: error: {flag} was renamed: use {new}' in err, err
    cli.build_parser().print_help()
    helptext = capsys.readouterr().out
    assert new in helptext and f'{flag} ' not in helptext


def test_an_old_flag_after_double_dash_is_left_alone():
    import argparse
    from snake_common.cli_support import parse_args
    ap = argparse.ArgumentParser()
    ap.add_argument('rest', nargs='*')
    assert parse_args(ap, ['--', '--tail']).rest == ['--tail']


def test_an_old_calibration_key_is_refused_naming_the_new_one():
    from snake_driver.calibration import CalibrationError, parse_calibration
    data = {'defaults': {'max_speed_rad_s': 3.0},
            'joints': {'joint_1_yaw': {'channel': 0}, 'joint_1_pitch': {'channel': 1}}}
    with pytest.raises(CalibrationError, match=r'old.yaml: defaults.max_speed_rad_s was '
                                               'renamed: use servo_max_speed_rad_s'):
        parse_calibration(data, ['joint_1_yaw', 'joint_1_pitch'], 'old.yaml')
