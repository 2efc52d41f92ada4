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
gait_node's loop without ROS: the dt rule, the watchdog, the IMU queue, the throttling.

And the command path's report (actuation/timing): how far ahead the commands go.
"""

import pytest

from snake_gait.loop import COMMAND_DELIVERY_S, EVENT_WARN_PERIOD_S, GaitLoop
from snake_gait.loop import IMU_QUEUE_MAX
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams


class _Recorder:
    """A generator that records the dt and the samples of each step."""

    def __init__(self, params):
        from snake_gait.generator import GaitGenerator
        self.gen = GaitGenerator(params)
        self.steps = []

    def __getattr__(self, name):
        return getattr(self.gen, name)

    def step(self, dt, sensors=None):
        self.steps.append((dt, sensors))
        return self.gen.step(dt, sensors)


def make(**settings):
    params = GaitParams(head_correction='feedback')
    rec = _Recorder(params)
    return GaitLoop(params, GaitNodeSettings(**settings), generator=rec), rec


def test_dt_is_one_period_first_then_the_clock_difference_and_zero_when_it_goes_back():
    loop, rec = make(rate_hz=40.0)
    for t_ns in (10**12, 10**12 + 30_000_000, 10**12 + 10_000_000, 10**12 + 20_000_000):
        loop.tick(t_ns)
    # The difference in integer ns, then to seconds: not a difference of float seconds.
    assert [dt for dt, _ in rec.steps] == [0.025, 30_000_000 * 1e-9, 0.0, 10_000_000 * 1e-9]


def test_watchdog_stops_once_after_the_timeout_and_says_so():
    loop, rec = make(command_timeout_s=0.11)
    assert loop.gait_command(['omega'], [2.0], 1.0) == []
    ticks = [loop.tick(int(round((1.0 + 0.02 * i) * 1e9))) for i in range(1, 12)]
    stops = [i for i, t in enumerate(ticks) if t.watchdog_stopped]
    assert stops == [5]                    # 1.12 s: the first tick more than 0.11 s after
    assert 'stopping (omega -> 0)' in ticks[5].log[0].text
    assert loop.gen.targets['omega'] == 0.0


def test_imu_samples_reach_the_next_tick_with_their_ages_and_the_queue_is_bounded():
    loop, rec = make()
    loop.imu(10, 0, (0.0, 0.0, 0.0, 1.0), 0.1, 10.005)         # stamp 10.0 s: trusted
    loop.imu(10, 500_000_000, None, 0.2, 10.01)                  # in the future: arrival
    loop.tick(10_020_000_000)
    samples = rec.steps[-1][1]
    assert [s.yaw_rate_rad_s for s in samples] == [0.1, 0.2]
    assert samples[0].age_s == pytest.approx(0.02)
    assert samples[1].age_s == pytest.approx(0.02 - 0.01 + 0.01)   # arrival less latency
    assert samples[1].yaw_rad is None
    for i in range(IMU_QUEUE_MAX + 10):
        loop.imu(10, 30_000_000, None, float(i), 10.04)
    loop.tick(10_040_000_000)
    rates = [s.yaw_rate_rad_s for s in rec.steps[-1][1]]
    assert len(rates) == IMU_QUEUE_MAX and rates[0] == 10.0       # the oldest dropped
    loop.tick(10_060_000_000)
    assert rec.steps[-1][1] is None                               # none since


def test_a_bad_input_is_said_once_per_kind_and_period_on_the_node_clock():
    loop, _ = make()
    said = []
    for i in range(10):                 # 10 bad samples in 0.9 s: one line
        said += loop.imu(10, 0, None, float('nan'), 10.0 + 0.1 * i)
    said += loop.imu(10, 0, (0.0, 0.0, 0.0, 0.0), 0.0, 10.95)     # another kind: said
    said += loop.imu(10, 0, None, float('nan'), 12.1)             # the period is over
    assert len(said) == 3
    assert 'angular_velocity.z' in said[0].text and 'zero norm' in said[1].text
    assert len(loop.gait_command(['omega'], [float('inf')], 1.0)) == 1
    assert loop.gait_command(['omega'], [float('inf')], 1.0 + EVENT_WARN_PERIOD_S / 10) == []


def test_cmd_vel_gains_follow_the_settings():
    loop, _ = make(cmd_vel_omega_gain=10.0, cmd_vel_gamma_gain=0.5)
    loop.cmd_vel(0.1, 0.2, 1.0)
    assert loop.gen.targets['omega'] == pytest.approx(1.0)
    assert loop.gen.targets['gamma'] == pytest.approx(0.1)
    loop.set_settings(GaitNodeSettings(cmd_vel_omega_gain=20.0, cmd_vel_gamma_gain=0.5))
    loop.cmd_vel(0.1, 0.2, 1.1)
    assert loop.gen.targets['omega'] == pytest.approx(2.0)


def test_a_reported_command_path_sends_the_commands_ahead_and_ages_the_imu_from_there():
    # driver_node reports its frames act 40 ms after they are sent, 50 frames/s: the
    # gait's outputs are for 40 ms + a tick + the delivery allowance later, and an IMU
    # sample is as old as it is against that time.
    loop, rec = make(rate_hz=50.0)
    log = loop.actuation_timing([0.04, 0.02])
    assert loop.command_lead_s == pytest.approx(0.04 + 0.02 + COMMAND_DELIVERY_S)
    assert len(log) == 1 and 'sent 65.0 ms ahead' in log[0].text
    assert loop.actuation_timing([0.04, 0.02]) == []      # said once per change
    loop.imu(1, 0, None, 0.3, 1.005)
    loop.tick(1_010_000_000)
    (sample,) = rec.steps[-1][1]
    assert sample.age_s == pytest.approx(0.01 + loop.command_lead_s)   # stamped 1.0 s
    learner = rec.gen._mix[-1][0].corr.learner
    assert learner.max_harmonic_hz == pytest.approx(25.0)
    assert learner.lag_s == GaitParams().feedback_lag_s
    # A faster tick shortens the lead by what the tick was.
    loop.set_settings(GaitNodeSettings(rate_hz=100.0))
    assert loop.command_lead_s == pytest.approx(0.04 + 0.01 + COMMAND_DELIVERY_S)
    # A new shape (a feedback setting changed) keeps the path's limit.
    loop.actuation_timing([0.12, 0.057])
    loop.set_params(loop.params.replace(feedback_learning_rate=0.3))
    assert rec.gen._mix[-1][0].corr.learner.max_harmonic_hz == pytest.approx(0.5 / 0.057)


@pytest.mark.parametrize('values', [[0.04], [0.04, 'x'], [0.04, 0.02, 0.02], [-0.01, 0.02],
                                    [0.04, 0.0], [0.9, 0.02], [float('inf'), 0.02],
                                    [0.04, float('nan')]])
def test_a_bad_command_path_report_is_refused_and_changes_nothing(values):
    loop, _rec = make()
    log = loop.actuation_timing(values)
    assert len(log) == 1 and log[0].level == 'warning' and 'actuation/timing' in log[0].text
    assert loop.command_lead_s == 0.0


def test_without_a_report_the_commands_are_for_the_tick():
    loop, rec = make()
    loop.imu(1, 0, None, 0.3, 1.005)
    loop.tick(1_010_000_000)
    assert loop.command_lead_s == 0.0
    assert rec.steps[-1][1][0].age_s == pytest.approx(0.01)
