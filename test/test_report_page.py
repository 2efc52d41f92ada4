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
What the demo shows a person: like windows, the learning, videos and pages a browser plays.

The comparison is measured over like windows, the learning is plotted, the videos are
H.264, and the index.html pages open, show and play in headless Chromium.
"""

import html.parser
import json
import os
import pathlib
import re

import numpy as np
import pytest

from snake_sim.cli import sim as cli
from snake_sim.evaluation import metrics, video

pytestmark = pytest.mark.sim


# Long enough for feedback to reach 10x with the realistic profile's LX-16A servo model
# (from gait cycle 4 after the ramp, t = 8.7 s).
DURATION_S = 11


@pytest.fixture(scope='module')
def demo(tmp_path_factory):
    """Run the demo's own path (feedback, pipeline, realistic IMU), short, small cameras."""
    out = tmp_path_factory.mktemp('demo') / 'results'
    rc = cli.main(['--compare', '--correction', 'feedback', '--pipeline', '--profile',
                   'realistic', '--duration-s', str(DURATION_S), '--camera-size-px', '64x48',
                   '--camera-rate-hz', '15', '--out', str(out), '--quiet'])
    assert rc == 0
    return out


def _report(path):
    return json.loads(pathlib.Path(path).read_text())


def test_both_columns_are_measured_over_the_same_number_of_cycles(demo):
    # feedback stands still first (its gyro bias), so its ramp ends later than off's: its
    # own window has fewer cycles. The comparison cuts both to the last N cycles of each.
    off = _report(demo / 'uncorrected' / 'report.json')
    on = _report(demo / 'corrected' / 'report.json')
    assert off['window']['cycles'] > on['window']['cycles'] >= 1
    summary = _report(demo / 'compare' / 'report.json')
    w = summary['windows']
    assert w['uncorrected']['cycles'] == w['corrected']['cycles'] == on['window']['cycles']
    assert w['uncorrected']['end_s'] == pytest.approx(off['window']['end_s'])
    assert w['uncorrected']['start_s'] > off['window']['start_s']
    assert w['corrected'] == on['window']
    # The uncorrected column is its peak over its own cut window, not its whole one.
    index = (demo / 'compare' / 'index.md').read_text()
    for label in ('uncorrected', 'corrected'):
        text = f'{w[label]["start_s"]:.2f}-{w[label]["end_s"]:.2f} s, {w[label]["cycles"]} ' \
            'cycles'
        assert f'{label}: {text}' in index
    row = summary['table']['head_yaw_rate_deg_s.peak']
    assert row['ratio'] == pytest.approx(row['uncorrected'] / row['corrected'])
    for link in re.findall(r'\]\(([^)]+)\)', index):               # every link resolves
        assert (demo / 'compare' / link).exists(), link


def test_the_learning_is_plotted_and_its_10x_point_found(demo, capsys):
    summary = _report(demo / 'compare' / 'report.json')
    info = summary['learning']
    peaks = info['cycles']['corrected']['peak_deg_s']
    ref = summary['table']['head_yaw_rate_deg_s.peak']['uncorrected']
    assert info['reference_peak_deg_s'] == pytest.approx(ref)
    assert len(peaks) >= 2
    hit = info['reached']
    assert hit is not None and all(p <= ref / 10 for p in peaks[hit['cycle'] - 1:])
    assert hit['cycle'] == 1 or peaks[hit['cycle'] - 2] > ref / 10
    assert info['last_cycle']['peak_deg_s'] == pytest.approx(peaks[-1])
    assert (demo / 'compare' / 'learning.png').stat().st_size > 5000


def test_cycle_peaks_and_the_first_cycle_below():
    # A gait at 1 Hz after an instant ramp: cycles are whole seconds; the yaw rate's
    # amplitude falls 10 % per cycle.
    rate_hz = 200.0
    t = np.arange(0, 6.0, 1 / rate_hz)
    omega = 2 * np.pi
    amp = np.radians(100.0) * 0.9 ** np.floor(t)
    series = {'t': t, 'phase': omega * t, 'omega': np.full_like(t, omega),
              'alpha': np.full_like(t, 0.5),
              'head_yaw_rate': amp * np.sin(2 * np.pi * 0.5 + omega * t * 3)}
    start, end, peaks = metrics.cycle_peaks(series, omega, 0.5, rate_hz)
    assert list(np.round(start)) == [0, 1, 2, 3, 4]
    assert peaks == pytest.approx(100.0 * 0.9 ** np.arange(5), rel=0.03)
    assert metrics.first_cycle_below(peaks, 75.0) == 3
    assert metrics.first_cycle_below([5.0, 50.0, 5.0], 10.0) == 2    # a relapse counts
    assert metrics.first_cycle_below([5.0, 50.0], 10.0) is None
    assert metrics.first_cycle_below([], 10.0) is None


def test_snake_sim_prints_the_figure_with_its_windows_and_the_learning(demo, capsys):
    summary = _report(demo / 'compare' / 'report.json')
    cli._print_compare(summary)
    out = capsys.readouterr().out
    row = summary['table']['head_yaw_rate_deg_s.peak']
    w = summary['windows']
    assert f'{row["uncorrected"] / row["corrected"]:.1f}x lower' in out
    assert f'last {w["corrected"]["cycles"]} steady cycles' in out
    assert 'learning: corrected is 10x below' in out and 'learning.png' in out


def test_videos_are_h264_mp4(demo):
    import av
    for path, frames in ((demo / 'compare' / 'camera_side_by_side.mp4', DURATION_S * 15),
                         (demo / 'corrected' / 'head_camera.mp4', DURATION_S * 15)):
        with av.open(str(path)) as box:
            stream = box.streams.video[0]
            assert stream.codec_context.name == 'h264'
            assert stream.codec_context.pix_fmt == 'yuv420p'
            n = sum(1 for _ in box.decode(stream))
        assert abs(n - frames) <= 2, path


def test_without_pyav_the_video_falls_back_to_mp4v_with_a_warning(tmp_path, monkeypatch,
                                                                  capsys):
    monkeypatch.setattr(video, 'h264_available', lambda: False)
    monkeypatch.setattr(video, '_warned', [])
    frames = [np.full((48, 63, 3), i * 10, np.uint8) for i in range(12)]   # odd width
    assert video.write_mp4(frames, 10.0, str(tmp_path / 'a.mp4')) == 'mp4v'
    assert video.write_mp4(frames, 10.0, str(tmp_path / 'b.mp4')) == 'mp4v'
    err = capsys.readouterr().err
    assert err.count('warning: PyAV') == 1 and 'browsers do not play' in err
    import cv2
    cap = cv2.VideoCapture(str(tmp_path / 'a.mp4'))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 12
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 64
    cap.release()
    assert video.write_mp4([], 10.0, str(tmp_path / 'c.mp4')) is None
    assert not (tmp_path / 'c.mp4').exists()


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ('src', 'href'):
                self.links.append(v)


@pytest.mark.parametrize('page', ['compare', 'uncorrected', 'corrected'])
def test_every_page_is_self_contained(demo, page):
    path = demo / page / 'index.html'
    parser = _Links()
    parser.feed(path.read_text())
    assert 'video' in parser.tags and 'table' in parser.tags
    assert parser.links
    for link in parser.links:
        if link.startswith('data:'):
            continue
        assert '://' not in link and not link.startswith('/'), link   # relative, local
        assert (path.parent / link).exists(), link
    text = path.read_text()
    bag = os.path.abspath(demo / ('corrected' if page == 'compare' else page) / 'bag')
    assert f'ros2 bag play --clock {bag}' in text


def test_the_compare_page_plays_in_chromium(demo, tmp_path):
    browser = pytest.importorskip('browser')
    pytest.importorskip('websocket', reason='websocket-client (requirements/test.txt) is needed '
                        "to speak Chromium's DevTools protocol")
    if browser.chromium_path() is None:
        pytest.skip('no chromium on PATH (tools/bootstrap.sh test installs the Debian package '
                    'chromium where it runs as root)')
    with browser.Browser(str(tmp_path)) as b:
        page = b.open_page((demo / 'compare' / 'index.html').as_uri())
        state = page.wait_for('(() => { const v = document.querySelector("video"); '
                              'return v.readyState >= 2 ? [v.readyState, v.duration, '
                              'v.videoWidth, v.videoHeight] : null; })()')
        assert state, 'the video never had data to show'
        ready, duration, width, height = state
        assert duration == pytest.approx(float(DURATION_S), abs=0.2)
        assert (width, height) == (2 * 2 * 64, 2 * 48)
        page.evaluate('document.querySelector("video").play()')
        played = page.wait_for('document.querySelector("video").currentTime > 0.3')
        assert played, 'the video did not play'
        sizes = page.evaluate('Array.from(document.images).map(i => i.naturalWidth)')
        assert len(sizes) == 3 and min(sizes) > 100       # every plot loaded
        page.evaluate('document.querySelector("video").pause()')
        shot = page.screenshot(str(tmp_path / 'compare_page.png'))
        page.pump(0.5)
        assert page.errors == []
        # A run's own page: its head-camera video and its two plots.
        run = b.open_page((demo / 'corrected' / 'index.html').as_uri())
        assert run.wait_for('document.querySelector("video").readyState >= 2')
        assert run.evaluate('document.querySelector("video").duration') == \
            pytest.approx(float(DURATION_S), abs=0.2)
        assert min(run.evaluate('Array.from(document.images).map(i => i.naturalWidth)')) > 100
        run.screenshot(str(tmp_path / 'run_page.png'))
        run.pump(0.5)
        assert run.errors == []
    assert os.path.getsize(shot) > 50_000
