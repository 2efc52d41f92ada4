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
Head-correction figures through the ROS pipeline in one process (test helper).

run_pipeline runs snake_sim.evaluation.episode.run_episode(pipeline=True): the gait at 50 Hz in
sim-owned time, the servos following each command from its own time
(snake_driver.actuation.ActuationChain), the head IMU of
snake_sim.physics.sensors.ImuModel (rate,
latency, noise, bias, orientation from SimParams); the same loop the pipeline benchmark
checks against sim_node and gait_node as processes (test/test_pipeline_nodes.py).
"""

import math

import numpy as np

from snake_gait.generator import GaitGenerator
from snake_sim.evaluation.episode import run_episode
from snake_sim.evaluation.metrics import lowpass


def run_pipeline(params, sim_params, duration_s, command_rate_hz=50.0, extrapolation_s=0.05,
                 generator=None, on_tick=None):
    """Run; return a dict: t, yaw_rate (true, rad/s), com_xy, rate_hz, events, generator."""
    gen = generator if generator is not None else GaitGenerator(params)
    events = []

    def on_step(sim, out, g):
        events.extend(out.events)
        if on_tick is not None:
            on_tick(sim.time_s, out, g)

    res = run_episode(params, sim_params, duration_s, pipeline=True,
                      command_rate_hz=command_rate_hz,
                      command_extrapolation_s=extrapolation_s, generator=gen,
                      on_step=on_step, metrics_fn=lambda *a: {})
    s = res.series
    return {'t': s['t'], 'yaw_rate': s['head_yaw_rate'], 'com_xy': s['com_xy'],
            'rate_hz': sim_params.physics_rate_hz, 'events': events, 'generator': gen}


def window_figures(res, start_s, end_s, about_turn=False):
    """
    Return (10 Hz-filtered peak, its RMS, unfiltered peak) of the head yaw rate, deg/s.

    about_turn: about the window's mean rate (a turning gait: the head turns with the body).
    """
    t = res['t']
    sel = (t >= start_s) & (t < end_s)
    raw = np.degrees(res['yaw_rate'])
    filt = lowpass(raw, res['rate_hz'])[sel]
    raw = raw[sel]
    if about_turn:
        filt = filt - np.mean(filt)
        raw = raw - np.mean(raw)
    return (float(np.max(np.abs(filt))), float(np.sqrt(np.mean(filt ** 2))),
            float(np.max(np.abs(raw))))


def heading_drift_deg_per_cycle(res, start_s, end_s, omega):
    """Return the drift of the direction of travel (centre of mass), deg per gait cycle."""
    t = res['t']
    period = 2.0 * math.pi / abs(omega)
    xy = res['com_xy']
    i0 = int(np.searchsorted(t, start_s))
    i1 = int(np.searchsorted(t, end_s)) - 1
    k = int(round(period * res['rate_hz']))
    d0 = xy[i0 + k] - xy[i0]
    d1 = xy[i1] - xy[i1 - k]
    turn = math.remainder(math.atan2(d1[1], d1[0]) - math.atan2(d0[1], d0[0]), 2.0 * math.pi)
    return math.degrees(turn) / ((t[i1] - t[i0]) / period - 1.0)
