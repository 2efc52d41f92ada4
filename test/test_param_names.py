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
Old (deprecated) names keep working for a release, each with a warning naming both names.

Every path: a dataclass keyword and attribute, a ROS parameter given in a params file or
with -p (parameter_overrides here; a real process for the file), `ros2 param set` of the
old name (set_parameters), a changed unit (driver_node's diagnostics_period, s, is now
diagnostics_rate_hz), and an old CLI flag.
"""

import gc

from node_process import run_until
import pytest

from snake_gait.params import GaitParams
from snake_gait.teleop import TeleopParams


@pytest.fixture(autouse=True)
def _collect_garbage():
    """Free the nodes' rcl handles in this process (see test_driver_lifecycle_node.py)."""
    yield
    gc.collect()


@pytest.mark.parametrize('old, new, value', [
    ('g', 'correction_gain', 2.0),
    ('h', 'correction_phase', 3.0),
    ('max_joint_speed_rad_s', 'servo_max_speed_rad_s', 4.0),
])
def test_gait_params_old_keyword_and_attribute(old, new, value):
    with pytest.warns(DeprecationWarning, match=f'{old} is deprecated .* use {new}'):
        p = GaitParams(**{old: value})
    assert getattr(p, new) == value
    with pytest.warns(DeprecationWarning, match=f'use {new}'):
        assert getattr(p, old) == value
    with pytest.warns(DeprecationWarning):
        assert getattr(p.replace(**{old: value + 0.5}), new) == value + 0.5
    with pytest.raises(ValueError, match=f'{new} = -1.0 is not allowed'):
        with pytest.warns(DeprecationWarning):
            GaitParams(**{old: -1.0})


def test_teleop_params_old_names_from_a_dict():
    with pytest.warns(DeprecationWarning, match='scale_omega is deprecated .* scale_omega_rad_s'):
        p = TeleopParams.from_dict({'scale_omega': 1.5, 'alpha_max': 0.9})
    assert (p.scale_omega_rad_s, p.alpha_max_rad) == (1.5, 0.9)


# -- ROS parameters -----------------------------------------------------------------------

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402, I100 (after the skip)


def test_gait_node_maps_old_overrides_and_sets(ros):
    from snake_gait.gait_node import GaitNode
    node = ros.add(GaitNode(context=ros.context, parameter_overrides=[
        Parameter('g', value=2.0), Parameter('command_timeout', value=0.25)]))
    assert node.get_parameter('correction_gain').value == 2.0
    assert node._params.correction_gain == 2.0                # the gait uses it
    assert node.get_parameter('g').value == 2.0               # the old name mirrors it
    assert node._loop.watchdog.timeout_s == 0.25
    # `ros2 param set gait_node h 3.0`: the new name follows (and the gait with it).
    assert node.set_parameters([Parameter('h', value=3.0)])[0].successful
    assert node.get_parameter('correction_phase').value == 3.0
    assert node._params.correction_phase == 3.0
    # And the other way round: a set of the new name updates the old one.
    assert node.set_parameters([Parameter('correction_gain', value=1.5)])[0].successful
    assert node.get_parameter('g').value == 1.5
    # A bad value under the old name is refused naming the new one.
    result = node.set_parameters([Parameter('g', value=6.0)])[0]
    assert not result.successful and 'correction_gain' in result.reason, result.reason
    assert node.get_parameter('correction_gain').value == 1.5
    assert node._fields._warned == {'g', 'h', 'command_timeout'}   # once each


def test_sim_node_maps_command_timeout(ros):
    from snake_sim.sim_node import SimNode
    node = ros.add(SimNode(context=ros.context, parameter_overrides=[
        Parameter('scene', value='flat'), Parameter('camera_enabled', value=False),
        Parameter('real_time', value=False), Parameter('command_timeout', value=0.75)]))
    assert node.get_parameter('command_timeout_s').value == 0.75
    assert node._timeout == 0.75
    assert node.set_parameters([Parameter('command_timeout', value=0.0)])[0].successful
    assert node._timeout == 0.0


def test_teleop_node_maps_scale_omega(ros):
    from snake_gait.teleop_node import TeleopNode
    node = ros.add(TeleopNode(context=ros.context, parameter_overrides=[
        Parameter('scale_omega', value=1.25)]))
    assert node.get_parameter('scale_omega_rad_s').value == 1.25
    assert node._core.params.scale_omega_rad_s == 1.25
    assert node.set_parameters([Parameter('alpha_max', value=0.8)])[0].successful
    assert node._core.params.alpha_max_rad == 0.8


def test_driver_node_converts_diagnostics_period_to_a_rate(ros, tmp_path):
    from snake_driver.driver_node import DriverNode
    node = ros.add(DriverNode(context=ros.context, parameter_overrides=[
        Parameter('autostart', value=False), Parameter('port', value=str(tmp_path / 'x')),
        Parameter('diagnostics_period', value=0.5), Parameter('reply_timeout', value=0.2),
        Parameter('reconnect.min_backoff', value=0.25)]))
    assert node.get_parameter('diagnostics_rate_hz').value == 2.0
    assert node.get_parameter('diagnostics_period').value == 0.5
    assert node.get_parameter('reply_timeout_s').value == 0.2
    assert node.get_parameter('reconnect.min_backoff_s').value == 0.25


def test_old_names_in_a_params_file_and_with_p_warn_once_naming_both(tmp_path):
    params = tmp_path / 'old.yaml'
    params.write_text('/**/gait_node:\n  ros__parameters:\n    g: 1.2\n'
                      '    command_timeout: 0.4\n    max_joint_speed_rad_s: 5.0\n')
    rc, out, _running = run_until('snake_gait.gait_node',
                                  ['--params-file', str(params), '-p', 'h:=8.0'],
                                  tmp_path / 'out.txt', 'gait_node: 9 segments')
    assert rc == 0, out
    for old, new in (('g', 'correction_gain'), ('h', 'correction_phase'),
                     ('command_timeout', 'command_timeout_s'),
                     ('max_joint_speed_rad_s', 'servo_max_speed_rad_s')):
        lines = [ln for ln in out.splitlines() if f'parameter {old} is deprecated' in ln]
        assert len(lines) == 1 and '[WARN]' in lines[0] and f'use {new}' in lines[0], out
    assert 'unknown parameter' not in out and 'Traceback' not in out, out


# -- CLI flags ------------------------------------------------------------------------------

def test_old_cli_flag_is_a_hidden_alias_that_warns(capsys):
    from snake_sim.cli import sim as cli
    with pytest.raises(SystemExit) as e:
        cli.main(['--alpha', '200', '--no-camera'])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert 'snake-sim: warning: --alpha is deprecated' in err and 'use --alpha-deg' in err
    assert '--alpha-deg 200 is not allowed' in err and '[0, 90] deg' in err
    cli.build_parser().print_help()
    helptext = capsys.readouterr().out
    assert '--alpha-deg' in helptext and '--alpha ' not in helptext
    assert '--duration-s' in helptext and '--correction-gain' in helptext


def test_old_cli_flag_with_equals_and_replay_flags():
    from snake_gait.cli_support import renamed_flags, RENAMED_FLAGS
    argv = ['bag', '--tail=2', '--duration', '5', '--', '--tail']
    assert renamed_flags(argv, RENAMED_FLAGS['snake-replay'], 'snake-replay') == \
        ['bag', '--tail-s=2', '--duration-s', '5', '--', '--tail']


def test_calibration_old_max_speed_key_still_works_with_a_warning():
    from snake_driver.calibration import parse_calibration
    data = {'defaults': {'max_speed_rad_s': 3.0},
            'joints': {'joint_1_yaw': {'channel': 0},
                       'joint_1_pitch': {'channel': 1, 'max_speed_rad_s': 2.0}}}
    with pytest.warns(FutureWarning, match=r'defaults.max_speed_rad_s is deprecated .* use '
                                           'servo_max_speed_rad_s'):
        cal = parse_calibration(data, ['joint_1_yaw', 'joint_1_pitch'], 'old.yaml')
    assert [j.servo_max_speed_rad_s for j in cal.joints] == [3.0, 2.0]
