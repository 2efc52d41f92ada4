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
snake-seek-pick: pick a colour target's HSV range from a saved image.

    snake-seek-pick frame.png --roi 60,40,12,20                    # prints the YAML
    snake-seek-pick frame.png --roi 60,40,12,20 --out config/seek/my_can.yaml

The range spans the given percentiles of the pixels inside the region of interest (x, y,
width, height in px; the target only), widened by a margin; a hue cluster around 0 (red)
gives a wrapping range (low > high). It reports how much of the region and of the rest of
the image the range selects, so a range that also takes the background shows at once.
Exit status: 0 done, 2 bad arguments, 1 failure.
"""

import argparse
import sys

import numpy as np

from snake_common.cli_support import ArgumentParser, parse_args, run_main
from snake_seek.detector import ColorDetector, ColorParams, HUE_MAX


def hsv_range(hsv_pixels, percentile=2.0, margin_hue=4, margin_sv=20):
    """
    Return (hue_range, saturation_range, value_range) spanning the pixels' percentiles.

    hsv_pixels: (N, 3) OpenCV HSV (hue 0 .. 179). percentile: the share cut at each end,
    %. A hue cluster that straddles 0 gives a wrapping range (low > high).
    """
    px = np.asarray(hsv_pixels, dtype=float).reshape(-1, 3)
    if px.shape[0] == 0:
        raise ValueError('the region of interest holds no pixels')
    lo, hi = percentile, 100.0 - percentile
    hue = px[:, 0]
    # Hue is circular: measure it shifted by half a turn too, and keep the tighter spread.
    period = HUE_MAX + 1
    shifted = (hue + period / 2.0) % period
    h0, h1 = np.percentile(hue, [lo, hi])
    s0, s1 = np.percentile(shifted, [lo, hi])
    if s1 - s0 < h1 - h0:
        h0 = (s0 - period / 2.0) % period
        h1 = (s1 - period / 2.0) % period
    h0 = int(round(h0 - margin_hue)) % period
    h1 = int(round(h1 + margin_hue)) % period
    sat = np.percentile(px[:, 1], [lo, hi])
    val = np.percentile(px[:, 2], [lo, hi])

    def clip(a, b):
        return (int(max(0, round(a - margin_sv))), int(min(255, round(b + margin_sv))))

    return (h0, h1), clip(*sat), clip(*val)


def _roi(text):
    try:
        x, y, w, h = (int(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: expected x,y,w,h in px') from None
    if min(x, y) < 0 or min(w, h) < 1:
        raise argparse.ArgumentTypeError(f'{text!r}: x, y must be >= 0 and w, h >= 1')
    return x, y, w, h


def build_parser():
    """Return the argument parser of snake-seek-pick."""
    ap = ArgumentParser(prog='snake-seek-pick', description='Pick the HSV range '
                        'of a colour target from a saved image (PNG, JPEG).')
    ap.add_argument('image', help='the image file')
    ap.add_argument('--roi', type=_roi, required=True,
                    help="the target's region: x,y,w,h in px")
    ap.add_argument('--percentile', type=float, default=2.0,
                    help="share of the region's pixels left out at each end, %% (default 2)")
    ap.add_argument('--height-m', dest='height', type=float, default=0.115,
                    help="the target's real height, m (default 0.115, a drink can)")
    ap.add_argument('--width-m', dest='width', type=float, default=0.066,
                    help="the target's real width, m (default 0.066)")
    ap.add_argument('--out', default=None, help='write the YAML here (default: print it)')
    return ap


def main(argv=None):
    """Run snake-seek-pick; returns the exit status."""
    return run_main('snake-seek-pick', _main, argv)


def _main(argv):
    import cv2
    import yaml
    ap = build_parser()
    args = parse_args(ap, argv)
    if not 0.0 <= args.percentile < 50.0:
        ap.error(f'--percentile {args.percentile:g}: it must be in [0, 50)')
    bgr = cv2.imread(args.image, cv2.IMREAD_COLOR)
    if bgr is None:
        sys.stderr.write(f'snake-seek-pick: error: cannot read image {args.image!r}\n')
        return 1
    x, y, w, h = args.roi
    rows, cols = bgr.shape[:2]
    if x + w > cols or y + h > rows:
        ap.error(f'--roi {x},{y},{w},{h} lies outside the {cols}x{rows} image')
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    hue, sat, val = hsv_range(hsv[y:y + h, x:x + w], args.percentile)
    try:
        params = ColorParams(hue_range=hue, saturation_range=sat, value_range=val,
                             target_height_m=args.height, target_width_m=args.width)
    except ValueError as e:
        ap.error(str(e))
    mask = ColorDetector(params).mask(bgr, bgr=True) > 0
    inside = np.zeros_like(mask)
    inside[y:y + h, x:x + w] = True
    in_share = mask[inside].mean()
    out_share = mask[~inside].mean() if (~inside).any() else 0.0
    doc = {'kind': 'color', 'hue_range': list(hue), 'saturation_range': list(sat),
           'value_range': list(val), 'target_height_m': args.height,
           'target_width_m': args.width, 'min_area_px': params.min_area_px,
           'open_px': params.open_px, 'close_px': params.close_px,
           'min_confidence': params.min_confidence}
    text = (f'# picked by snake-seek-pick from {args.image} roi {x},{y},{w},{h}: selects '
            f'{100 * in_share:.0f} % of the region, {100 * out_share:.2f} % of the rest\n'
            + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    if args.out:
        with open(args.out, 'w') as f:
            f.write(text)
        print(f'wrote {args.out}')
    else:
        sys.stdout.write(text)
    sys.stderr.write(f'snake-seek-pick: the range selects {100 * in_share:.0f} % of the '
                     f'region and {100 * out_share:.2f} % of the rest of the image\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
