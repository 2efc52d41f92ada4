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
Videos that a browser plays: H.264 (yuv420p) in MP4, through PyAV's libx264.

PyAV (`av` on PyPI) ships FFmpeg with libx264 in its wheels, so no system FFmpeg is
needed. Where it is missing, the frames are written with OpenCV's MPEG-4 Part 2 ('mp4v')
encoder instead, after one warning on stderr: such a file plays in VLC or mpv, not in a
browser or a Markdown preview.
"""

import sys

import numpy as np

CODEC = 'h264'
_warned: list[str] = []


def h264_available():
    """Return whether PyAV with an H.264 encoder can be imported."""
    try:
        import av
        av.codec.Codec('libx264', 'w')
    except Exception:   # ImportError, or a PyAV built without libx264
        return False
    return True


def _warn_once(text):
    if not _warned:
        _warned.append(text)
        sys.stderr.write(f'snake_robot: warning: {text}\n')


def write_mp4(frames, fps, path):
    """
    Write RGB frames ((H, W, 3) uint8, all one size; any iterable) to path as an MP4.

    Returns the codec written: 'h264' (PyAV, playable in browsers) or 'mp4v' (the OpenCV
    fallback, after a warning on stderr); None if there were no frames or neither encoder
    could write (nothing is written then). Odd sizes are padded by one pixel (H.264 in
    yuv420p needs even ones).
    """
    frames = iter(frames)
    first = next(frames, None)
    if first is None:
        return None
    if h264_available():
        _write_h264(first, frames, fps, path)
        return CODEC
    _warn_once('PyAV (pip install av) is missing: videos are MPEG-4 Part 2 (mp4v), which '
               'browsers do not play')
    return 'mp4v' if _write_mp4v(first, frames, fps, path) else None


def _even(img):
    h, w = img.shape[:2]
    if h % 2 or w % 2:
        img = np.pad(img, ((0, h % 2), (0, w % 2), (0, 0)), mode='edge')
    return np.ascontiguousarray(img, dtype=np.uint8)


def _write_h264(first, rest, fps, path):
    import fractions
    import itertools
    import av
    rate = fractions.Fraction(fps).limit_denominator(1000)
    first = _even(first)
    with av.open(path, mode='w', format='mp4', options={'movflags': '+faststart'}) as box:
        # The same file from the same frames: one thread, a fixed preset and quality.
        stream = box.add_stream('libx264', rate=rate,
                                options={'preset': 'medium', 'crf': '20', 'threads': '1'})
        stream.width, stream.height = first.shape[1], first.shape[0]
        stream.pix_fmt = 'yuv420p'
        for img in itertools.chain([first], rest):
            frame = av.VideoFrame.from_ndarray(_even(img), format='rgb24')
            for packet in stream.encode(frame):
                box.mux(packet)
        for packet in stream.encode():
            box.mux(packet)


def _write_mp4v(first, rest, fps, path):
    import itertools
    import cv2
    first = _even(first)
    writer = cv2.VideoWriter(path, cv2.VideoWriter.fourcc(*'mp4v'), float(fps),
                             (first.shape[1], first.shape[0]))
    if not writer.isOpened():
        return False
    try:
        for img in itertools.chain([first], rest):
            writer.write(cv2.cvtColor(_even(img), cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return True
