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

"""seek_node's rules without ROS (snake_seek.loop.SeekLoop): enabling, yielding, staleness."""

import math

import pytest

from snake_seek.behaviour import SeekParams
from snake_seek.detector import angles_to_ray
from snake_seek.loop import SeekLoop
from snake_seek.node_settings import SeekNodeSettings

T0 = 1000.0


def _loop(**settings):
    loop = SeekLoop(SeekParams(), SeekNodeSettings(**settings), '/snake/seek/enable')
    assert loop.start(T0).state == ('search' if settings.get('enabled') else 'idle')
    return loop


def _stamp(t_s):
    ns = int(round(t_s * 1e9))
    return ns // 10**9, ns % 10**9


def _see(loop, bearing_deg, distance_m, t_s, age_s=0.0):
    xyz = angles_to_ray(math.radians(bearing_deg), 0.0) * distance_m
    return loop.target(*(float(v) for v in xyz), *_stamp(t_s - age_s), t_s)


def test_disabled_it_ignores_targets_and_sends_nothing():
    loop = _loop()
    assert _see(loop, 20.0, 2.0, T0).log == ()
    assert loop.target(math.nan, 0.0, 1.0, *_stamp(T0), T0).log == ()    # no warning either
    for k in range(5):
        out = loop.tick(T0 + 0.05 * k)
        assert out.command is None and out.state is None


def test_enabled_it_steers_by_the_newest_point_and_says_each_state_once():
    loop = _loop()
    out = loop.set_enabled(True, T0)
    assert out.state == 'search' and out.log[0].level == 'info'
    _see(loop, 20.0, 2.0, T0 + 0.01)
    out = loop.tick(T0 + 0.05)
    assert out.state == 'approach' and out.command.gamma > 0.0          # left
    assert out.command.omega == pytest.approx(SeekParams().approach_omega_rad_s)
    _see(loop, -20.0, 2.0, T0 + 0.06)
    out = loop.tick(T0 + 0.10)
    assert out.state is None and out.command.state == 'approach'        # no change, no state
    name, values = loop.diagnostics(T0 + 0.30)
    assert name == 'approach' and values['enabled'] == 'true'
    assert values['target_age_s'] == '0.24'


def test_disabling_sends_one_stop_and_enabling_before_the_tick_drops_it():
    loop = _loop(enabled=True)
    loop.tick(T0 + 0.05)
    out = loop.set_enabled(False, T0 + 0.06)
    assert out.state == 'idle'
    stop = loop.tick(T0 + 0.10).command
    assert (stop.omega, stop.alpha, stop.gamma) == (0.0, SeekParams().approach_alpha_rad, 0.0)
    assert loop.tick(T0 + 0.15).command is None
    assert loop.set_enabled(False, T0 + 0.16) == ((None, None, ()))        # no change
    loop.set_enabled(True, T0 + 0.17)
    loop.set_enabled(False, T0 + 0.18)
    loop.set_enabled(True, T0 + 0.19)
    out = loop.tick(T0 + 0.20)
    assert out.command.state == 'search' and out.command.omega > 0.0      # no stop first


def test_another_nodes_command_disables_it_without_a_stop_unless_told_not_to_yield():
    loop = _loop(enabled=True)
    loop.tick(T0 + 0.05)
    out = loop.other_command(T0 + 0.07)
    assert out.state == 'idle' and not loop.enabled
    assert out.log[0].level == 'warning' and '/snake/seek/enable' in out.log[0].text
    assert loop.tick(T0 + 0.10).command is None
    stubborn = _loop(enabled=True, yield_to_others=False)
    assert stubborn.other_command(T0 + 0.07) == ((None, None, ()))
    assert stubborn.enabled and stubborn.tick(T0 + 0.10).command is not None


def test_stale_and_bad_points_count_as_not_seen_with_one_warning_per_kind_and_period():
    loop = _loop(enabled=True, target_timeout_s=0.5)
    lines = []
    for k in range(10):                         # 0.5 s of stale and not-finite points
        t = T0 + 0.05 * k
        lines += _see(loop, 10.0, 2.0, t, age_s=3.0).log
        lines += loop.target(math.nan, 0.0, 1.0, *_stamp(t), t).log
        lines += loop.target(0.0, 0.0, 0.0, *_stamp(t), t).log
        assert loop.tick(t + 0.01).command.state == 'search'            # never seen
    assert [line.level for line in lines] == ['warning', 'warning']
    assert '3.000 s old' in lines[0].text and 'not finite' in lines[1].text
    lines = _see(loop, 10.0, 2.0, T0 + 2.1, age_s=3.0).log             # 2 s on: again
    assert len(lines) == 1
    # Unstamped: new on arrival; 0.4 s old: within target_timeout_s.
    xyz = (float(v) for v in angles_to_ray(math.radians(10.0), 0.0) * 2.0)
    assert loop.target(*xyz, 0, 0, T0 + 2.2).log == ()
    assert loop.tick(T0 + 2.25).command.state == 'approach'
    assert _see(loop, 10.0, 2.0, T0 + 2.3, age_s=0.4).log == ()
