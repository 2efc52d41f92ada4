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
snake-replay is the nodes' loops: every replayed topic reaches sim_node's SimLoop.

test_sim_loop_node.py shows that sim_node and SimLoop agree bit for bit; here a
joint_commands replay agrees bit for bit with a SimLoop driven by hand (sim-owned time,
each message handed to SimLoop.command when the simulation reaches its receive time,
stamped with it), and a gait/command replay with the in-process pipeline
(run_episode(pipeline=True): gait_node's GaitLoop and sim_node's SimLoop).
"""

import math
import time

import numpy as np
import pytest

from snake_gait.generator import GaitGenerator
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.loop import Clocks, SimLoop
from snake_sim.physics.params import SimNodeSettings, SimParams
from snake_sim.replay import runner as replay

pytestmark = pytest.mark.sim

FLAT = SimParams(objects=())
ALPHA_41 = math.radians(41.0)
FAST = {'omega_accel_rad_s2': 10.0, 'alpha_rate_rad_s': 2.0}
JS = 'sensor_msgs/msg/JointState'


def _joint_commands():
    """Return (times, messages): a gait's commands with a subset, a bad one and a gap."""
    gen = GaitGenerator(GaitParams(omega=3.9, alpha=ALPHA_41, **FAST))
    times, msgs = [], []
    for k in range(60):                           # 1.2 s at 50 Hz
        o = gen.step(0.02)
        times.append(k * 0.02)
        msgs.append(replay.JointMessage(tuple(o.names), tuple(o.positions.tolist()),
                                        tuple(o.velocities.tolist())))
    # Between the ticks (not on a physics step): one joint, with a velocity; a bad one.
    times += [0.3037, 0.3041]
    msgs += [replay.JointMessage(('joint_3_yaw',), (0.3,), (-2.0,)),
             replay.JointMessage(('joint_3_yaw',), (math.nan,), ())]
    # After a silence longer than sim_node's command_timeout_s (0.5 s): the pose held, then
    # followed again.
    times.append(2.0)
    msgs.append(msgs[30]._replace(velocities=()))
    order = np.argsort(times, kind='stable')
    return [times[i] for i in order], [msgs[i] for i in order]


def _by_hand(times, msgs, sp, duration_s, extrapolation_s):
    """Return the targets, target velocities and positions after every physics step."""
    n_steps = int(round(duration_s * sp.physics_rate_hz))
    settings = SimNodeSettings(real_time=False, publish_clock=True, camera_enabled=False,
                               command_extrapolation_s=extrapolation_s)
    clock = {'ns': 0}                              # /clock: sim time
    loop = SimLoop(sp, settings, Clocks(time.monotonic_ns, lambda: clock['ns']))
    rows = []
    pending = list(zip(times, msgs))

    def deliver():
        clock['ns'] = int(round(loop.sim.time_s * 1e9))
        while pending and pending[0][0] <= loop.sim.time_s + 1e-9:
            t, m = pending.pop(0)
            loop.command(m.names, m.positions, m.velocities, *divmod(int(round(t * 1e9)),
                                                                     10**9))

    def on_step(outputs):
        sim = loop.sim
        rows.append((sim._targets.copy(), sim._target_vel.copy(),
                     np.array(sim.joint_positions)))
        if len(rows) == n_steps:
            loop.stop()
        else:
            deliver()

    loop.on_step = on_step
    try:
        deliver()
        while not loop.finished:
            loop.tick()
        held = loop.holding, loop.received, loop.rejected
    finally:
        loop.close()
    return tuple(np.array([r[i] for r in rows]) for i in range(3)), held


@pytest.mark.parametrize('extrapolation_s', [0.05, 0.0])
def test_a_joint_commands_replay_is_sim_node_s_loop(extrapolation_s):
    times, msgs = _joint_commands()
    rec = replay.Recording('mem', 'mcap', '/snake/joint_commands', JS, 'joint_commands',
                           tuple(times), tuple(msgs), {'/snake/joint_commands': JS})
    res = replay.run_replay(rec, GaitParams(), FLAT, tail_s=0.5,
                            extrapolation_s=extrapolation_s)
    (targets, target_vel, positions), (holding, received, rejected) = _by_hand(
        times, msgs, FLAT, res.episode.duration_s, extrapolation_s)
    s = res.episode.series
    assert s['joint_targets'].shape == targets.shape == (600, len(res.episode.joint_names))
    # Bit for bit, every physics step: the same commands at the same times, followed alike.
    assert np.array_equal(s['joint_targets'], targets)
    assert np.array_equal(s['joint_target_vel'], target_vel)
    assert np.array_equal(s['joint_positions'], positions)
    assert res.stats.used == received == 62 and rejected == 1
    assert res.stats.skipped == {'non_finite': 1}
    # sim_node's timeout held the pose in the silence (the measured angles, not the last
    # targets), and the message after it was followed.
    t = s['t']
    before, after = (int(np.searchsorted(t, x)) for x in (1.6, 1.9))
    assert not np.array_equal(targets[before], targets[after])
    assert np.array_equal(targets[after], targets[after + 10])
    assert not holding
    j = res.episode.joint_names.index('joint_3_yaw')
    assert targets[-1, j] == pytest.approx(msgs[-1].positions[j])
    assert np.abs(targets[:, j]).max() > 0.2


def test_a_gait_command_replay_is_the_in_process_pipeline():
    # One command at 0 s, no watchdog: what snake-sim --pipeline runs from the start.
    rec = replay.Recording('mem', 'mcap', '/snake/gait/command', JS, 'gait_command', (0.0,),
                           (replay.JointMessage(('omega', 'alpha'), (3.9, ALPHA_41), ()),),
                           {'/snake/gait/command': JS})
    res = replay.run_replay(rec, GaitParams(**FAST), FLAT, command_timeout_s=0.0,
                            duration_s=1.5)
    live = run_episode(GaitParams(omega=3.9, alpha=ALPHA_41, **FAST), FLAT, 1.5,
                       pipeline=True)
    for key in ('joint_targets', 'joint_positions', 'omega', 'alpha'):
        assert np.array_equal(res.episode.series[key], live.series[key]), key
    assert np.abs(live.series['joint_targets'][-20:]).max() > 0.1
