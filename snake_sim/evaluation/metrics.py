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
Gait metrics over steady cycles, as pure functions of recorded time series (numpy).

The window (docs/simulation.md): the gait generator ramps omega and alpha in from rest, so
the window opens at the first gait-cycle boundary (unwrapped phase a multiple of 2 pi) at
least settle_cycles after both have reached their targets (within 1 %), and closes at the
last cycle boundary of the run: whole cycles only. With omega = 0 there are no cycles; the
window is then the part of the run after the ramp plus 1 s and the per-cycle figures are
None.
"""

import math

import numpy as np
from scipy import signal

YAW_RATE_LOWPASS_HZ = 10.0
RAMP_TOLERANCE = 0.01
KEYS = ('head_yaw_rate_deg_s.peak', 'head_yaw_rate_deg_s.rms',
        'head_yaw_rate_deg_s.peak_unfiltered', 'head_yaw_rate_deg_s.rms_unfiltered',
        'head_yaw_rate_about_turn_deg_s.peak', 'head_yaw_rate_about_turn_deg_s.rms',
        'head_yaw_rate_about_turn_deg_s.peak_unfiltered', 'speed_m_s',
        'body_lengths_per_cycle', 'heading_drift_deg_per_cycle',
        'camera_shift_px_per_frame.rms', 'camera_shift_px_per_frame.peak',
        'camera_yaw_vs_travel_deg.rms', 'camera_yaw_vs_travel_deg.peak',
        'joint_tracking_error_deg.rms', 'joint_tracking_error_deg.peak', 'real_time_factor')


def lowpass(x, rate_hz, cutoff_hz=YAW_RATE_LOWPASS_HZ):
    """Return x low-passed without phase lag (2nd-order Butterworth, forward and back)."""
    x = np.asarray(x, dtype=float)
    if cutoff_hz >= rate_hz / 2.0 or x.size < 16:
        return x.copy()
    b, a = signal.butter(2, cutoff_hz / (rate_hz / 2.0))
    return signal.filtfilt(b, a, x)


def wrap(angle):
    """Wrap angles (rad) to (-pi, pi]."""
    return -((-np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi)


def steady_window(t, phase, omega, alpha, omega_target, alpha_target, settle_cycles=1.0):
    """
    Return (i0, i1, marks): the sample range [i0, i1] of the steady window.

    t (s), phase (rad, unwrapped), omega (rad/s) and alpha (rad): the gait's live values per
    sample; the targets are what they ramp to. marks: the sample indices of the cycle
    boundaries from i0 to i1 (len(marks) - 1 whole cycles; empty when there are no full
    cycles in the run, or omega_target is 0).
    """
    t = np.asarray(t, dtype=float)
    phase = np.asarray(phase, dtype=float)
    none = np.zeros(0, dtype=int)
    ok = ((np.abs(np.asarray(omega) - omega_target)
           <= RAMP_TOLERANCE * abs(omega_target) + 1e-9)
          & (np.abs(np.asarray(alpha) - alpha_target)
             <= RAMP_TOLERANCE * abs(alpha_target) + 1e-9))
    bad = np.flatnonzero(~ok)
    ramp_end = 0 if bad.size == 0 else int(bad[-1]) + 1
    last = t.size - 1
    if ramp_end >= last:
        return last, last, none
    if omega_target == 0.0:
        i0 = int(np.searchsorted(t, t[ramp_end] + 1.0))
        return min(i0, last), last, none
    ph = phase if omega_target > 0 else -phase
    start = ph[ramp_end] + settle_cycles * 2.0 * math.pi
    k0 = math.ceil(start / (2.0 * math.pi) - 1e-9)
    k1 = math.floor(ph[last] / (2.0 * math.pi) + 1e-9)
    if k1 <= k0:
        return last, last, none
    marks = np.searchsorted(ph, np.arange(k0, k1 + 1) * 2.0 * math.pi - 1e-9)
    marks = np.minimum(marks, last)
    return int(marks[0]), int(marks[-1]), marks


def cycle_peaks(series, omega_target, alpha_target, physics_rate_hz):
    """
    Return (start_s, end_s, peak_deg_s): every whole gait cycle after the ramp, and its peak.

    The cycles are those of steady_window with no settling (from the first cycle boundary
    after the ramp to the last of the run); the peak is of |head yaw rate| after the 10 Hz
    low-pass, deg/s, as head_yaw_rate_deg_s.peak. Empty arrays when there is no whole cycle.
    """
    t = np.asarray(series['t'], dtype=float)
    _i0, _i1, marks = steady_window(t, series['phase'], series['omega'], series['alpha'],
                                    omega_target, alpha_target, settle_cycles=0.0)
    if len(marks) < 2:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    rate = np.abs(np.degrees(lowpass(series['head_yaw_rate'], physics_rate_hz)))
    peaks = np.array([rate[a:b + 1].max() for a, b in zip(marks[:-1], marks[1:])])
    return t[marks[:-1]], t[marks[1:]], peaks


def first_cycle_below(peaks, limit):
    """
    Return the index of the first cycle from which every cycle's peak is at most limit.

    None if the last cycle is above it (or there are no cycles): a run that dips below and
    comes back up has not got there.
    """
    above = np.flatnonzero(np.asarray(peaks, dtype=float) > limit)
    start = 0 if above.size == 0 else int(above[-1]) + 1
    return start if start < len(peaks) else None


def peak_rms(x):
    """Return {'peak': max |x|, 'rms': root mean square of x}, or Nones if x is empty."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return {'peak': None, 'rms': None}
    return {'peak': float(np.max(np.abs(x))), 'rms': float(np.sqrt(np.mean(x * x)))}


# A phase correlation whose peak response is this low did not find one shift: on the
# checkered floor its lines can line up with the wrong ones, and the estimate is then off by
# tens of pixels (seen: -15.7 px between frames whose head yaw differs by 0.12 deg).
MIN_PHASE_RESPONSE = 0.3


def image_shifts(frames, responses=None):
    """
    Return the horizontal shift (px) from each frame to the next (cv2.phaseCorrelate).

    Positive: the scene moved right in the image, i.e. the camera turned left. If responses
    is a list, each estimate's peak response (0 to 1, the confidence) is appended to it.
    """
    import cv2
    if len(frames) < 2:
        return np.zeros(0)
    h, w = frames[0].shape[:2]
    win = cv2.createHanningWindow((w, h), cv2.CV_64F)
    gray = [cv2.cvtColor(np.ascontiguousarray(f), cv2.COLOR_RGB2GRAY).astype(np.float64)
            for f in frames]
    out = np.empty(len(gray) - 1)
    for i in range(len(gray) - 1):
        (dx, _dy), resp = cv2.phaseCorrelate(gray[i], gray[i + 1], win)
        out[i] = dx
        if responses is not None:
            responses.append(resp)
    return out


def travel_direction(t, xy, period_s):
    """
    Return the direction of travel (rad) per sample: the chord of xy over one period.

    The chord from t - T/2 to t + T/2 averages the body wave out; samples closer than T/2 to
    either end get NaN.
    """
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    out = np.full(t.size, np.nan)
    if not math.isfinite(period_s) or period_s <= 0.0:
        return out
    lo = np.searchsorted(t, t - period_s / 2.0)
    hi = np.searchsorted(t, t + period_s / 2.0)
    valid = (t - period_s / 2.0 >= t[0]) & (t + period_s / 2.0 <= t[-1])
    hi = np.minimum(hi, t.size - 1)
    d = xy[hi] - xy[lo]
    moving = valid & (np.hypot(d[:, 0], d[:, 1]) > 1e-6)
    out[moving] = np.arctan2(d[moving, 1], d[moving, 0])
    return out


def compute_metrics(series, omega_target, alpha_target, body_length_m, physics_rate_hz,
                    frames=None, frame_times=None, settle_cycles=1.0):
    """
    Return the metrics dict (nested; keys in KEYS by dotted path) of one recorded run.

    series: dict of arrays per sample: t, phase (unwrapped), omega, alpha, head_yaw,
    head_yaw_rate, com_xy, body_yaw, joint_targets, joint_positions. frames and frame_times:
    head-camera images and their times (optional). Unavailable figures are None.
    """
    t = series['t']
    i0, i1, marks = steady_window(t, series['phase'], series['omega'], series['alpha'],
                                  omega_target, alpha_target, settle_cycles)
    n_cyc = max(0, len(marks) - 1)
    sl = slice(i0, i1 + 1)
    duration = float(t[i1] - t[i0])
    yaw_rate = lowpass(series['head_yaw_rate'], physics_rate_hz)
    out: dict = {'window': {'start_s': float(t[i0]), 'end_s': float(t[i1]),
                            'cycles': int(n_cyc), 'settle_cycles': float(settle_cycles),
                            'yaw_rate_lowpass_hz': YAW_RATE_LOWPASS_HZ}}
    out['head_yaw_rate_deg_s'] = peak_rms(np.degrees(yaw_rate[sl])) if i1 > i0 else \
        peak_rms([])
    # The low-pass hides chatter above 10 Hz: the raw figures sit beside the filtered ones.
    raw = peak_rms(np.degrees(np.asarray(series['head_yaw_rate'], dtype=float)[sl])
                   if i1 > i0 else [])
    out['head_yaw_rate_deg_s']['peak_unfiltered'] = raw['peak']
    out['head_yaw_rate_deg_s']['rms_unfiltered'] = raw['rms']
    # While turning (gamma != 0) the head must turn with the body: its swing is the yaw rate
    # about the mean turning rate over the window (the same as above when going straight).
    if i1 > i0:
        swing = np.degrees(yaw_rate[sl])
        out['head_yaw_rate_about_turn_deg_s'] = peak_rms(swing - np.mean(swing))
        swing = np.degrees(np.asarray(series['head_yaw_rate'], dtype=float)[sl])
        raw = peak_rms(swing - np.mean(swing))
    else:
        out['head_yaw_rate_about_turn_deg_s'] = peak_rms([])
        raw = peak_rms([])
    out['head_yaw_rate_about_turn_deg_s']['peak_unfiltered'] = raw['peak']

    com = np.asarray(series['com_xy'])
    if n_cyc >= 1:
        chords = np.diff(com[marks], axis=0)
        path = float(np.sum(np.hypot(chords[:, 0], chords[:, 1])))
        out['speed_m_s'] = path / duration if duration > 0 else None
        out['body_lengths_per_cycle'] = path / n_cyc / body_length_m
        yaw = np.unwrap(np.asarray(series['body_yaw'])[marks])
        out['heading_drift_deg_per_cycle'] = float(math.degrees((yaw[-1] - yaw[0]) / n_cyc))
        period = duration / n_cyc
    else:
        d = com[i1] - com[i0]
        out['speed_m_s'] = float(math.hypot(d[0], d[1]) / duration) if duration > 0 else None
        out['body_lengths_per_cycle'] = None
        out['heading_drift_deg_per_cycle'] = None
        period = math.nan

    travel = travel_direction(t, com, period)
    dev = wrap(np.asarray(series['head_yaw']) - travel)[sl]
    dev = dev[np.isfinite(dev)]
    out['camera_yaw_vs_travel_deg'] = peak_rms(np.degrees(dev))

    err = np.asarray(series['joint_targets'])[sl] - np.asarray(series['joint_positions'])[sl]
    out['joint_tracking_error_deg'] = peak_rms(np.degrees(err).ravel())

    out['camera_shift_px_per_frame'] = dict(peak_rms([]), rejected_frames=None)
    if frames is not None and len(frames) >= 2:
        ft = np.asarray(frame_times, dtype=float)
        inside = np.flatnonzero((ft >= t[i0]) & (ft <= t[i1]))
        if inside.size >= 2:
            responses: list = []
            shifts = image_shifts([frames[i] for i in inside], responses)
            confident = np.asarray(responses) >= MIN_PHASE_RESPONSE
            out['camera_shift_px_per_frame'] = peak_rms(shifts[confident])
            out['camera_shift_px_per_frame']['rejected_frames'] = int(np.sum(~confident))
    return out


def metrics_after_warmup(series, warmup_s, body_length_m, physics_rate_hz, frames=None,
                         frame_times=None):
    """
    Return compute_metrics over the samples from warmup_s (s) on, against their own gait.

    For a run whose gait was not started by the recorder (sim_node's report, the pipeline
    benchmark): the targets are the gait's last omega and alpha, and the window opens at
    the first cycle boundary after warmup_s (no further settling). The window start_s, and
    'warmup_s', say where it began.
    """
    t = np.asarray(series['t'], dtype=float)
    i0 = int(np.searchsorted(t, warmup_s - 1e-9))
    if i0 >= t.size - 1:
        raise ValueError(f'warmup_s = {warmup_s!r} is not allowed: the run ends at '
                         f'{t[-1] if t.size else 0.0:.3f} s')
    part = {k: v[i0:] for k, v in series.items()}
    omega = float(part['omega'][-1])
    alpha = float(part['alpha'][-1])
    if not (math.isfinite(omega) and math.isfinite(alpha)):
        omega = alpha = 0.0
    out = compute_metrics(part, omega, alpha, body_length_m, physics_rate_hz, frames,
                          frame_times, settle_cycles=0.0)
    out['window']['warmup_s'] = float(warmup_s)
    out['per_minute'] = _per_minute(part, omega, alpha, body_length_m, physics_rate_hz)
    return out


def _per_minute(part, omega, alpha, body_length_m, physics_rate_hz):
    # A long run (two minutes or more) is also measured minute by minute, so that a slow
    # growth (an unstable loop, a drifting bias) shows as a trend, not as one averaged figure.
    t = np.asarray(part['t'], dtype=float)
    if t.size < 2 or t[-1] - t[0] < 120.0:
        return []
    rows = []
    start = t[0]
    while start + 60.0 <= t[-1] + 1e-9:
        sel = (t >= start - 1e-9) & (t < start + 60.0 - 1e-9)
        m = compute_metrics({k: v[sel] for k, v in part.items()}, omega, alpha,
                            body_length_m, physics_rate_hz, settle_cycles=0.0)
        rows.append({'start_s': float(start),
                     'peak': m['head_yaw_rate_deg_s']['peak'],
                     'peak_unfiltered': m['head_yaw_rate_deg_s']['peak_unfiltered'],
                     'rms': m['head_yaw_rate_deg_s']['rms'],
                     'heading_drift_deg_per_cycle': m['heading_drift_deg_per_cycle']})
        start += 60.0
    return rows


def get_key(metrics, dotted):
    """Return metrics['a']['b'] for dotted 'a.b' (None if absent)."""
    node = metrics
    for part in dotted.split('.'):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node
