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
Benchmark of the simulation: real-time factor, physics steps per second, camera cost.

    .venv/bin/python bench/sim_rtf.py [--duration-s 20]

The runs are the in-process pipeline (run_episode(pipeline=True)): gait_node's loop at 50 Hz
and sim_node's loop in lockstep, the code the nodes run, without ROS's messaging; each case
also on the direct path (the gait stepped at the physics rate on the exact head yaw, sim
only) for comparison. Targets on the 2-core machine, on the pipeline: >= 10x real time
headless without camera on the wheel ground, >= 3x with the 160x120 camera at 30 fps.
Prints figures; asserts nothing.
"""

import argparse
import math
import time

from snake_gait.params import GaitParams
from snake_sim.evaluation.episode import run_episode
from snake_sim.physics.params import SimParams
from snake_sim.physics.sim import SnakeSim


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--duration-s', dest='duration',
                    type=float, default=20.0, help='sim seconds per run')
    args = ap.parse_args()
    gait = GaitParams.from_winding(math.pi / 3.0, omega=1.25 * math.pi,
                                   head_correction='kinematic')
    print(f'thesis gait, kinematic correction, {args.duration:g} s of sim time per run, '
          '240 Hz physics')
    cases = [
        ('wheels, no camera', SimParams(), False),
        ('wheels, camera 160x120 @ 30 fps', SimParams(objects=('cubes',)), True),
        ('isotropic, no camera', SimParams(ground='isotropic'), False),
        ('wheels, camera 320x240 @ 30 fps',
         SimParams(objects=('cubes',), camera_width_px=320, camera_height_px=240), True),
    ]
    targets = {'wheels, no camera': 10.0, 'wheels, camera 160x120 @ 30 fps': 3.0}
    for label, params, camera in cases:
        res = run_episode(gait, params, args.duration, camera=camera, pipeline=True)
        direct = run_episode(gait, params, args.duration, camera=camera)
        target = targets.get(label)
        verdict = '' if target is None else \
            f'  (target >= {target:g}x: {"met" if res.real_time_factor >= target else "MISSED"})'
        print(f'  {label:34s} real-time factor {res.real_time_factor:6.1f}x   '
              f"{res.steps / res.wall_time_s:7.0f} steps/s (the nodes' loops){verdict}\n"
              f'  {"":34s}   direct path {direct.real_time_factor:6.1f}x   '
              f'{direct.steps / direct.wall_time_s:7.0f} steps/s (sim only)')

    with SnakeSim(SimParams()) as sim:
        sim.set_joint_targets([0.5] + [0.0] * (len(sim.joint_names) - 1))
        sim.step(240)
        n = 2400
        t0 = time.perf_counter()
        sim.step(n)
        step_s = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        for _ in range(n):
            sim.client.stepSimulation()
        bare_s = (time.perf_counter() - t0) / n
    print(f'  SnakeSim.step (wheel forces + state): {1 / step_s:7.0f} steps/s '
          f'({step_s * 1e6:.0f} us); bare stepSimulation: {1 / bare_s:7.0f} steps/s '
          f'({bare_s * 1e6:.0f} us)')
    for w, h in ((160, 120), (320, 240)):
        with SnakeSim(SimParams(objects=('cubes',), camera_width_px=w,
                                camera_height_px=h)) as sim:
            sim.render_camera()
            t0 = time.perf_counter()
            for _ in range(50):
                sim.render_camera()
            print(f'  TinyRenderer {w}x{h}: {(time.perf_counter() - t0) / 50 * 1e3:.1f} ms '
                  'per frame')


if __name__ == '__main__':
    main()
