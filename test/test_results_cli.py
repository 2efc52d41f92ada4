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

"""snake-results when its runs through the nodes cannot run or fail: said, and exit 1."""

import pytest
from snake_sim.cli import results


def test_without_rclpy_it_says_so_before_any_run_and_writes_nothing(
        tmp_path, monkeypatch, capsys):
    # A venv made for the demo only (no rclpy): make results used to write a page with
    # every section through the nodes left out, and exit 0.
    monkeypatch.setattr(results, '_node_modules_missing', lambda: 'rclpy, diagnostic_msgs')

    def no_run(*_args, **_kwargs):
        raise AssertionError('a run started')
    monkeypatch.setattr(results, 'run_cases', no_run)
    monkeypatch.setattr(results, 'in_process_section', no_run)
    assert results.main(['--out', str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith('snake-results: error: the runs through the nodes need rclpy, '
                          'diagnostic_msgs, which ')
    assert '`make results`' in err and '--no-nodes' in err
    assert not (tmp_path / 'results.md').exists()


def test_failed_node_runs_are_said_and_fail_the_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(results, '_node_modules_missing', lambda: '')
    monkeypatch.setattr(results, 'node_cases', lambda quick: (['a', 'b'], ['c']))
    good = {'section': 'headline', 'row': 'ideal', 'clock': 'lockstep', 'mode': 'off',
            'peak': 200.0, 'peak_unfiltered': 210.0, 'rms': 150.0}
    # 'a' ran, 'b' and the real-time 'c' failed (run_cases gives None for a failed run).
    monkeypatch.setattr(results, 'run_cases',
                        lambda cases, *_args: [dict(good) if c == 'a' else None
                                               for c in cases])
    monkeypatch.setattr(results, 'in_process_section', lambda *_args: {})
    written = []
    monkeypatch.setattr(results, 'write_markdown', lambda path, *_args: written.append(path))
    assert results.main(['--out', str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith('snake-results: 2 of 3 runs through the nodes failed, and '
                          'results.md leaves them out')
    assert written == [str(tmp_path / 'results.md')]


def test_the_node_modules_are_found_in_the_test_venv():
    pytest.importorskip('rclpy')     # make test-compat's venv has none
    assert results._node_modules_missing() == ''
