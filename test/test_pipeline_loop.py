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
The in-process pipeline is the nodes' loops: sim_node's SimLoop driven by gait_node's GaitLoop.

test_sim_loop_node.py shows that sim_node and SimLoop agree bit for bit; here
run_episode(pipeline=True) agrees bit for bit with a SimLoop driven by hand as the
lockstep pipeline drives it (gait_node's GaitLoop ticking at each /clock, its output sent
as joint_commands stamped as gait_node stamps them, each head/imu sample reaching the gait
at its delivery time): so an in-process figure is a figure of the nodes' own code.
"""

import numpy as np
import pytest

from snake_gait.loop import GaitLoop
from snake_gait.node_settings import GaitNodeSettings
from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.loop import CLOCK, Clocks, IMU, SimLoop
from snake_sim.physics.params import SimNodeSettings, SimParams

pytestmark = pytest.mark.sim

THESIS = {'alpha': 0.7163, 'omega': 3.927}
# A late, noisy, biased gyro without orientation: the gait's feedback reads every sample.
SIM = {'imu_latency_s': 0.03, 'imu_rate_hz': 100.0, 'imu_orientation': 'absent',
       'gyro_noise_rad_s': 0.01, 'gyro_bias_rad_s': 0.02}


def _by_hand(gp, sp, duration_s, actuation):
    """Return the joint targets and positions after every physics step of the nodes' loops."""
    n_steps = int(round(duration_s * sp.physics_rate_hz))
    gait = GaitLoop(gp, GaitNodeSettings(rate_hz=50.0))
    settings = SimNodeSettings(real_time=False, publish_clock=True, lockstep=True,
                               lockstep_period_s=0.02, camera_enabled=False,
                               command_timeout_s=0.0, command_extrapolation_s=0.05,
                               actuation=actuation)
    sim = SimLoop(sp, settings, Clocks(lambda: 0, lambda: 0))
    rows = []
    if sim.actuation_timing is not None:     # sim_node's actuation/timing, to gait_node
        gait.set_actuation_timing(*sim.actuation_timing)

    def on_step(outputs):
        for pub in outputs.publications:
            if pub.kind == IMU:                # reaches gait_node at its delivery time
                s = pub.data
                now_ns = max(pub.stamp_ns, int(round(s.delivery_s * 1e9)))
                sec, nanosec = divmod(pub.stamp_ns, 10**9)
                now_s = sec + nanosec * 1e-9 if now_ns == pub.stamp_ns else now_ns * 1e-9
                gait.imu(sec, nanosec, s.orientation, s.angular_velocity[2], now_s)
        rows.append((sim.sim._targets.copy(), np.array(sim.sim.joint_positions)))
        if len(rows) == n_steps:
            sim.stop()

    sim.on_step = on_step
    try:
        sim.tick()                             # the first period: no command
        while not sim.finished:
            clock = [p for p in sim.clock_timer().publications if p.kind == CLOCK]
            t_ns = clock[-1].stamp_ns          # gait_node's timer fires at this /clock
            out = gait.tick(t_ns).output
            stamp_ns = t_ns + int(round(gait.command_lead_s * 1e9))
            sim.command(list(out.names), out.positions.tolist(), out.velocities.tolist(),
                        *divmod(stamp_ns, 10**9))
    finally:
        sim.close()
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


@pytest.mark.parametrize('actuation', ['ideal', 'lsc'])
def test_the_pipeline_is_sim_node_s_loop_driven_by_gait_node_s_loop(actuation):
    gp = GaitParams(head_correction='feedback', **THESIS)
    sp = SimParams(**SIM)
    res = run_episode(gp, sp, 1.5, pipeline=True, actuation=actuation)
    targets, positions = _by_hand(gp, sp, 1.5, actuation)
    assert res.series['joint_targets'].shape == targets.shape == (360, len(res.joint_names))
    # Bit for bit, every physics step: the same commands, at the same times, followed alike.
    assert np.array_equal(res.series['joint_targets'], targets)
    assert np.array_equal(res.series['joint_positions'], positions)
    # And the gait moves the snake by the end (not two runs at rest: the feedback mode
    # first waits out the gyro's bias, then ramps in).
    assert np.abs(targets[-20:]).max() > 0.02
