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

"""A command line's defaults are the fields' defaults (snake_common.fields), not restated."""

import dataclasses
import math

from snake_gait.params import GaitParams
from snake_sim.cli.sim import build_parser, params_from_args
from snake_sim.physics.params import SimNodeSettings, SimParams


def test_snake_sim_without_options_runs_the_fields_defaults():
    ap = build_parser()
    args = ap.parse_args([])
    sim, gaits = params_from_args(args, ap)
    node = SimNodeSettings()
    # The scene is sim_node's default; every other SimParams field its own default.
    assert sim == SimParams(objects=node.scene)
    assert (args.actuation, args.baud) == (node.actuation, node.actuation_baud)
    # The gait: GaitParams' defaults but for what snake-sim sets on purpose (it moves:
    # omega 1.25 pi, alpha from the 60 deg winding angle).
    run = gaits['run']
    assert run == dataclasses.replace(GaitParams(), omega=1.25 * math.pi, alpha=run.alpha)
    assert run.alpha != GaitParams().alpha


def test_snake_sim_help_states_the_fields_defaults():
    text = ' '.join(build_parser().format_help().split())
    sp, gp = SimParams(), GaitParams()
    for stated in (f'Hz (default {sp.physics_rate_hz:g})',
                   f'servo speed limit, rad/s (default {sp.servo_max_speed_rad_s:g})',
                   f'WxH px (default {sp.camera_width_px}x{sp.camera_height_px})',
                   f'frames per second (default {sp.camera_rate_hz:g})',
                   f'body waves (default {gp.kn:g})',
                   f"coupling phase h, in units of beta ('fixed'; default {gp.correction_phase})",
                   f'(default {SimNodeSettings().scene})'):
        assert stated in text, stated


def test_snake_sim_checks_its_options_against_the_fields_ranges(capsys):
    # The ranges are the fields' too: a bad value is a usage error naming the option (it used
    # to pass --baud -3 unchecked, or to name the field instead of the option).
    import pytest
    for argv, option, text in ((['--baud', '-3'], '--baud', '[0, 1e+07] bit/s'),
                               (['--n-segments', '1'], '--n-segments', '[2, 64]'),
                               (['--physics-rate-hz', '5'], '--physics-rate-hz', '[30, 10000] Hz'),
                               (['--servo-max-speed-rad-s', '500'], '--servo-max-speed-rad-s',
                                '(0, 100] rad/s')):
        with pytest.raises(SystemExit) as e:
            build_parser().parse_args(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert f'argument {option}' in err and text in err, err
