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

"""The plots a person reads: legends on no curve and in words, axes in m on one scale."""

import types

import matplotlib
import numpy as np
import pytest

matplotlib.use('Agg')


@pytest.fixture
def figures(monkeypatch):
    """Collect each figure saved during the test: per axes, its limits, labels, legend."""
    from matplotlib.figure import Figure
    saved = []
    real = Figure.savefig

    def savefig(self, *args, **kwargs):
        real(self, *args, **kwargs)
        renderer = self.canvas.get_renderer()   # drawn by savefig: extents are known
        axes = []
        for ax in self.axes:
            legend = ax.get_legend()
            axes.append(types.SimpleNamespace(
                xlim=ax.get_xlim(), ylim=ax.get_ylim(), xlabel=ax.get_xlabel(),
                ylabel=ax.get_ylabel(), box=ax.get_window_extent(renderer),
                legend=None if legend is None else legend.get_window_extent(renderer),
                texts=[] if legend is None else [t.get_text() for t in legend.get_texts()]))
        saved.append(types.SimpleNamespace(axes=axes, bbox=self.bbox.frozen()))
    monkeypatch.setattr(Figure, 'savefig', savefig)
    return saved


def _legend_clear_of_axes(fig):
    """Yield the legend texts of fig, asserting each legend is off its axes and on the page."""
    for ax in fig.axes:
        if ax.legend is None:
            continue
        assert not ax.legend.overlaps(ax.box), ax.texts
        assert ax.legend.x1 <= fig.bbox.x1 + 1 and ax.legend.y0 >= fig.bbox.y0 - 1, \
            'legend cut off'
        yield from ax.texts


def _run(label, amplitude_deg, start_s):
    t = np.arange(0.0, 10.0, 1 / 240)
    rate = np.radians(amplitude_deg) * np.sin(2 * np.pi * 0.625 * t)
    w = {'start_s': start_s, 'end_s': start_s + 4.8, 'cycles': 3}
    return types.SimpleNamespace(
        series={'t': t, 'head_yaw_rate': rate},
        sim_params=types.SimpleNamespace(physics_rate_hz=240.0),
        metrics={'window': w, 'head_yaw_rate_deg_s': {'peak': amplitude_deg}})


def test_the_compare_plot_keeps_its_legend_off_the_peaks(tmp_path, figures):
    from snake_sim.evaluation.report import plot_yaw_rate
    runs = {'uncorrected': _run('uncorrected', 230.0, 4.2),
            'corrected': _run('corrected', 8.0, 5.5)}
    plot_yaw_rate(runs, str(tmp_path / 'p.png'))
    texts = [t for fig in figures for t in _legend_clear_of_axes(fig)]
    assert any(t.startswith('uncorrected (peak 230.0 deg/s over 4.20-9.00 s, 3 cycles)')
               for t in texts), texts
    # Both windows drawn, below the curves: neither hides a peak.
    assert figures[0].axes[0].ylim[0] < -230.0


def test_the_gait_demo_legend_is_words_and_off_the_curves(tmp_path, figures):
    from snake_gait import demo
    assert demo.main(['--duration-s', '2', '--out', str(tmp_path)]) == 0
    texts = [t for fig in figures for t in _legend_clear_of_axes(fig)]
    assert 'fixed (g = 1, h = 8.28)' in texts and 'off (no correction)' in texts
    assert not any('{' in t or "'" in t for t in texts), texts


def test_gait_survey_panels_share_one_scale_in_metres(tmp_path, figures):
    from snake_sim.evaluation import gait_survey
    ms = gait_survey.survey(['serpentine', 'turn_in_place'], duration_s=4.0)
    gait_survey.plot_top_views(ms, str(tmp_path / 'g.png'))
    axes = figures[0].axes
    spans = {(round(np.diff(ax.xlim)[0], 9), round(np.diff(ax.ylim)[0], 9)) for ax in axes}
    assert len(spans) == 1                                   # one scale for all panels
    (sx, sy), = spans
    assert sx == pytest.approx(sy)                           # equal on both axes
    assert all(ax.xlabel == 'x (m)' for ax in axes)
    assert axes[0].ylabel == 'y (m)'
    # The serpentine's path (the longest) fits its panel; turning in place sits centred.
    xy = ms[0].result.series['com_xy']
    lo, hi = axes[0].xlim
    assert lo <= xy[:, 0].min() and xy[:, 0].max() <= hi
