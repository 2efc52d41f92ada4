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

"""The seek task in process: scenes, a short run that reaches the can, snake-sim --task seek."""

import json
import math

import numpy as np
import pytest

from snake_sim.physics.seek_scene import (CORRIDOR_M, fixed_layout, random_layout,
                                          target_bearing_rad, target_gap_m)

pytestmark = pytest.mark.sim


def _corridor_distance(p, can):
    t = np.clip(np.dot(p, can) / np.dot(can, can), 0.0, 1.0)
    return float(np.linalg.norm(p - t * can))


def test_random_layouts_keep_to_the_task_and_repeat_by_seed():
    for seed in range(30):
        lay = random_layout(seed)
        assert 2.0 <= lay.can_distance_m <= 4.0
        assert abs(lay.can_bearing_rad) <= math.radians(60.0)
        assert len(lay.distractors) == 5
        can = np.array(lay.can_start_frame)
        for d in lay.distractors:
            assert _corridor_distance(np.array([d.ahead_m, d.left_m]), can) >= CORRIDOR_M
            assert d.rgba[0] < 0.5 or d.rgba[1] > 0.5     # nothing red among them
        assert random_layout(seed) == lay
    assert random_layout(1) != random_layout(2)
    bearings = [random_layout(s).can_bearing_rad for s in range(30)]
    assert min(bearings) < -0.5 and max(bearings) > 0.5     # both sides


def test_the_ground_truth_of_a_placed_can():
    from snake_sim.physics.params import SimParams
    from snake_sim.physics.seek_scene import build_seek_scene
    from snake_sim.physics.sim import SnakeSim
    lay = fixed_layout(2.5, math.radians(30.0), start=(1.0, -2.0, 2.0))
    with SnakeSim(lay.sim_params(SimParams(n_segments=3))) as sim:
        bodies = build_seek_scene(sim.client, lay)
        xyz = sim.client.getBasePositionAndOrientation(bodies['can'][0])[0]
        assert xyz[:2] == pytest.approx(lay.can_xy)
        assert math.degrees(target_bearing_rad(sim, lay.can_xy)) == pytest.approx(30.0, abs=0.5)
        assert target_gap_m(sim, lay.can_xy) == pytest.approx(2.5 - 0.033, abs=0.01)


def test_episode_ends_when_on_step_says_done():
    from snake_gait.params import GaitParams
    from snake_sim.evaluation.episode import run_episode
    seen = []

    def on_step(sim, out, gen):
        seen.append(sim.time_s)
        return sim.time_s >= 0.5

    res = run_episode(GaitParams(n_segments=3, omega=2.0), duration_s=5.0, pipeline=True,
                      on_step=on_step, on_start=lambda sim: seen.append('start'),
                      metrics_fn=lambda *a: {})
    assert seen[0] == 'start'
    assert res.duration_s == pytest.approx(0.5, abs=0.03)
    assert res.series['t'][-1] == pytest.approx(res.duration_s)


def test_a_short_seek_from_an_easy_start_reaches_the_can_and_stops():
    from snake_sim.evaluation.seek_task import run_seek, SeekTask
    task = SeekTask(layout=fixed_layout(1.5, math.radians(15.0), start=(0.0, 0.0, 0.7)),
                    mode='tuned', duration_s=30.0)
    res = run_seek(task)
    r = res.report
    assert r['reached'] and r['arrived']
    assert 2.0 < r['time_to_reach_s'] < 20.0
    stop = task.seek.stop_distance_m
    # Stopped near the set distance, did not hit the can, and stayed stopped.
    assert stop - 0.15 < r['final_gap_m'] < stop + 0.15
    assert r['least_gap_m'] > 0.1
    assert r['path_length_m'] > 1.0
    assert r['detection_rate'] > 0.8
    assert r['detection_rate_in_view'] > 0.95
    assert r['bearing_error_deg']['p50'] < 1.0
    assert r['state_time_s']['arrived'] >= 0.9
    assert r['state_time_s']['idle'] == 0.0
    # The centre of mass ended up near the can.
    cx, cy = task.layout.can_xy
    end = np.array([res.path['head_x'][-1], res.path['head_y'][-1]])
    assert np.hypot(*(end - (cx, cy))) < stop + 0.25


def test_the_same_seed_gives_the_same_run():
    from snake_sim.evaluation.seek_task import run_seek, SeekTask
    task = SeekTask(layout=random_layout(7), mode='feedback', duration_s=4.0)
    a, b = run_seek(task), run_seek(task)
    assert np.array_equal(a.path['com_x'], b.path['com_x'])
    assert np.array_equal(a.path['state'], b.path['state'])
    assert a.report['detection_rate'] == b.report['detection_rate'] > 0.0


def test_the_seek_commands_the_gait_at_seek_nodes_rate_not_at_every_gait_tick():
    # seek_node's own loop at its rate_hz: at 2 Hz the first command (and the gait's start)
    # comes at 0.5 s, at the default 20 Hz within the first tenth of a second.
    from snake_seek.node_settings import SeekNodeSettings
    from snake_sim.evaluation.seek_task import run_seek, SeekTask
    layout = fixed_layout(2.0, 0.0)
    starts = {}
    for rate in (2.0, 20.0):
        task = SeekTask(layout=layout, mode='kinematic', duration_s=1.5, profile='ideal',
                        node=SeekNodeSettings(enabled=True, rate_hz=rate))
        r = run_seek(task).report
        assert r['params']['seek_node']['rate_hz'] == rate
        starts[rate] = r['gait_start_s']
    assert 0.5 <= starts[2.0] < 0.6
    assert starts[20.0] < 0.15


def test_distractors_in_view_are_not_taken_for_the_can():
    # The can behind the snake, a wall of green boxes ahead: it searches (turning), and
    # every detection it makes on the way is the can, not a box.
    from snake_sim.evaluation.seek_task import run_seek, SeekTask
    from snake_sim.physics.seek_scene import Distractor
    wall = tuple(Distractor('box', 1.2, left, (0.08, 0.08, 0.1), (0.1, 0.6, 0.2, 1.0))
                 for left in (-0.4, 0.0, 0.4))
    task = SeekTask(layout=fixed_layout(3.0, math.radians(179.0), wall), mode='tuned',
                    duration_s=6.0, profile='ideal')
    r = run_seek(task).report
    assert not r['arrived']
    assert r['state_time_s']['search'] > 2.0
    assert r['false_detection_rate'] == 0.0
    assert r['bearing_error_deg']['max'] < 2.0


def test_snake_sim_task_seek_writes_the_report_the_plot_and_the_video(tmp_path, capsys):
    from snake_sim.cli.sim import main
    out = tmp_path / 'seek'
    assert main(['--task', 'seek', '--can-distance-m', '1.2', '--can-bearing-deg', '-10',
                 '--correction', 'feedback', '--duration-s', '25', '--quiet',
                 '--seek-set', 'turn_gain=1.0', '--seek-set', 'search_first_direction=-1',
                 '--out', str(out)]) == 0
    r = json.loads((out / 'report.json').read_text())
    assert r['reached'] is True and r['params']['mode'] == 'feedback'
    assert r['params']['profile'] == 'realistic'
    assert r['layout']['can_bearing_deg'] == pytest.approx(-10.0)
    assert r['params']['seek']['turn_gain'] == 1.0
    assert r['params']['seek']['search_first_direction'] == -1
    assert (out / 'seek_path.png').stat().st_size > 10000
    if 'head_camera_video' in r['files']:     # where OpenCV can encode mp4
        assert (out / 'head_camera.mp4').stat().st_size > 1000
    assert 'wrote' in capsys.readouterr().out
    with pytest.raises(SystemExit) as info:
        main(['--task', 'seek', '--correction', 'fixed', '--out', str(out)])
    assert info.value.code == 2
    assert "--correction 'fixed': the seek task takes one of off" in capsys.readouterr().err
    for bad, message in (('turn=1', "--seek-set 'turn=1': expected NAME=VALUE"),
                         ('turn_gain=fast', "'fast' is not a number"),
                         ('turn_gain=20', 'turn_gain = 20.0 is not allowed: it must be in '
                          '[0, 10] rad/rad')):
        with pytest.raises(SystemExit):
            main(['--task', 'seek', '--seek-set', bad, '--out', str(out)])
        assert message in capsys.readouterr().err
