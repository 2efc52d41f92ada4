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

"""docs/results.md's section through controller_manager, from the bench's committed figures."""

import json
import pathlib

from snake_sim.cli import results

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIGURES = ROOT / 'docs' / 'results' / results.ROS2_CONTROL_FIGURES


def _row(path, mode, peak, speed=0.4, rep=0, delay=None):
    q = {'median': delay, 'p95': 2 * delay, 'n': 10} if delay is not None else None
    return {'path': path, 'mode': mode, 'repeat': rep, 'peak_deg_s': peak, 'speed_m_s': speed,
            'real_time_factor': 1.0, 'delay_s': q, 'error_rad': q}


def _cells(lines):
    table = [line for line in lines if line.startswith('| ') and '---' not in line][1:]
    return {(c[0], c[1]): c for c in
            ([x.strip() for x in line.strip('|').split('|')] for line in table)}


def test_the_section_gives_each_path_s_ratio_against_its_own_off_and_the_direct_path():
    rows = [_row('direct', 'off', 240.0), _row('direct', 'tuned', 12.0),
            _row('trajectory', 'off', 230.0, delay=0.0001),
            _row('trajectory', 'tuned', 11.5, speed=0.404, delay=0.0002)]
    lines = results.markdown_ros2_control({'date': '2026-12-25', 'revision': 'abc1234',
                                           'clock': 'system', 'repeats': 1, 'rows': rows})
    assert lines[0] == '## Through controller_manager (ros2_control)'
    assert 'revision abc1234' in lines[2] and 'does not re-run it' in lines[2]
    cells = _cells(lines)
    assert cells[('direct', 'tuned')][4] == '20.0'                # 240 / 12
    assert cells[('trajectory', 'tuned')][4] == '20.0'            # 230 / 11.5
    assert cells[('trajectory', 'tuned')][5] == '100 %'           # of the direct path's x
    assert cells[('trajectory', 'tuned')][7] == '+1.0 %'          # 0.404 against 0.4
    assert cells[('trajectory', 'tuned')][8] == '0.2 / 0.4'       # delay ms, median / p95
    assert cells[('direct', 'off')][5] == ''                      # no ratio of direct to itself


def test_a_cell_of_several_rounds_is_the_median_run_with_the_range_beside_it():
    rows = [_row('direct', 'off', 240.0), _row('forward', 'off', 250.0)]
    rows += [_row('forward', 'feedback', peak, speed=s, rep=i)
             for i, (peak, s) in enumerate([(30.0, 0.41), (115.0, 0.42), (60.0, 0.43)])]
    cells = _cells(results.markdown_ros2_control({'repeats': 3, 'rows': rows}))
    row = cells[('forward', 'feedback')]
    assert row[2] == '60.00' and row[3] == '30.00 - 115.00' and row[6] == '0.4300'


def test_no_figures_no_section():
    assert results.markdown_ros2_control({}) == []
    assert results.markdown_ros2_control(None) == []


def test_the_committed_figures_render_with_the_default_stream_and_the_direct_path():
    summary = json.loads(FIGURES.read_text())
    paths = {r['path'] for r in summary['rows']}
    assert {'direct', 'trajectory', 'forward'} <= paths
    lines = results.markdown_ros2_control(summary)
    cells = _cells(lines)
    for mode in ('off', 'tuned', 'feedback'):
        assert ('trajectory', mode) in cells and ('direct', mode) in cells
