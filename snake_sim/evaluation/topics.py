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
What the nodes would publish during an in-process run, when they would publish it (no ROS).

run_episode(record_topics=True) keeps a TopicLog; snake_sim.replay.bag writes it as a
rosbag2 with the nodes' own message builders. It holds, in sim time:

- gait: gait_node's ticks (joint_commands and gait/state): every tick of the pipeline
  (run_episode(pipeline=True), gait_node's 50 Hz at exact multiples of its period); in a
  run whose gait steps every physics step, the gait's output sampled at gait_node's rate,
  as gait_node would have sent it (sampled_gait says so);
- state: sim_node's joint_states, odom, body/odom and TF at state_rate_hz (50 Hz), each at
  the first physics step at or after it is due, as sim_node publishes them;
- imu: head/imu samples as sim_node sends them (snake_sim.physics.sensors.ImuModel: rate,
  latency, noise, orientation or none, covariances), the pipeline's own samples when the
  gait reads them, else a model of the same SimParams.

The camera's frames are the episode's own (EpisodeResult.frames at camera_rate_hz).
"""

import numpy as np

from snake_sim.messages import StateSample
from snake_sim.physics.sensors import advance, ImuModel

STATE_RATE_HZ = 50.0     # sim_node's state_rate_hz default
GAIT_RATE_HZ = 50.0      # gait_node's rate_hz default


class TopicLog:
    """The timed contents of the nodes' topics during one run (see the module docstring)."""

    def __init__(self, sim_params, state_rate_hz=STATE_RATE_HZ, gait_rate_hz=GAIT_RATE_HZ,
                 imu_model=None):
        """imu_model: the ImuModel whose samples the gait reads (None: a model of its own)."""
        self.sim_params = sim_params
        self.state_rate_hz = float(state_rate_hz)
        self.gait_rate_hz = float(gait_rate_hz)
        self.gait = []         # (t_s, GaitOutput)
        self.state = []        # (t_s, StateSample)
        self.imu = []          # (delivery_s, ImuSample, orientation cov, angular cov)
        self.sampled_gait = False
        self._own_imu = imu_model is None
        self._imu_model = ImuModel(sim_params) if imu_model is None else imu_model
        self._next_state = 0.0
        self._next_gait = 1.0 / self.gait_rate_hz   # gait_node's timer: first tick after 1 period

    def gait_tick(self, t_s, out):
        """Log the gait's output out (a GaitOutput) of the tick at t_s (s): every tick."""
        self.gait.append((float(t_s), _copy(out)))

    def gait_sample(self, t_s, out):
        """Log out at gait_node's rate when the gait runs faster (every physics step)."""
        self.sampled_gait = True
        if t_s + 1e-9 >= self._next_gait:
            self._next_gait = advance(self._next_gait, 1.0 / self.gait_rate_hz, t_s)
            self.gait.append((float(t_s), _copy(out)))

    def after_step(self, sim, imu_samples=None):
        """
        Log what sim_node publishes after the physics step just made (sim: a SnakeSim).

        imu_samples: the samples the pipeline's ImuModel delivered in this step (None: the
        log's own model takes them).
        """
        t = sim.time_s
        if self._own_imu:
            imu_samples = self._imu_model.update(t, sim.imu)
        model = self._imu_model
        for s in imu_samples or ():
            self.imu.append((s.delivery_s, s, model.orientation_covariance(s.t_s),
                             model.angular_velocity_covariance(s.t_s)))
        if t + 1e-9 >= self._next_state:
            self._next_state = advance(self._next_state, 1.0 / self.state_rate_hz, t)
            self.state.append((t, StateSample.of(sim)))


def _copy(out):
    # A generator may reuse its arrays (a replay driver does): keep this tick's values.
    return out._replace(positions=np.array(out.positions, dtype=float),
                        velocities=np.array(out.velocities, dtype=float))
