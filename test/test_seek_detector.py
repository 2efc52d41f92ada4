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

"""The target detector: bearing against known geometry, misses, distractors, bad YAML."""

import math

import cv2
import numpy as np
import pytest

from snake_common.resources import config_path
from snake_seek import detector
from snake_seek.detector import (ColorParams, Detection, load_detector, NOT_FOUND,
                                 pixel_angles)
from snake_seek.pick import hsv_range, main as pick_main

W, H = 160, 120
HFOV = math.radians(57.8)
FX = (W / 2.0) / math.tan(HFOV / 2.0)
K = [FX, 0.0, (W - 1) / 2.0, 0.0, FX, (H - 1) / 2.0, 0.0, 0.0, 1.0]
RED = (200, 15, 15)


def _floor():
    rng = np.random.default_rng(1)
    img = np.empty((H, W, 3), np.uint8)
    img[:H // 2] = (235, 235, 240)                       # sky
    img[H // 2:] = rng.integers(70, 200, size=(H - H // 2, W, 1))   # grey floor
    return img


def _can_image(bearing_rad, distance_m, colour=RED, img=None, height_m=0.115, width_m=0.066):
    """Draw a can as the pinhole puts it: centred at the bearing, depth distance_m."""
    img = _floor() if img is None else img
    u = (W - 1) / 2.0 - FX * math.tan(bearing_rad)
    depth = distance_m * math.cos(bearing_rad)
    w = FX * width_m / depth
    h = FX * height_m / depth
    x0, x1 = int(round(u - w / 2.0)), int(round(u + w / 2.0))
    y0 = int(round((H - 1) / 2.0 - h / 2.0))
    img[max(0, y0):max(0, y0 + int(round(h))), max(0, x0):x1] = colour
    return img


def _default():
    return load_detector(config_path('seek/red_can.yaml'))


@pytest.mark.parametrize('bearing_deg', [-27.0, -15.0, -4.0, 0.0, 3.0, 11.0, 26.0])
@pytest.mark.parametrize('distance_m', [0.5, 1.5, 3.5])
def test_bearing_of_a_synthetic_can_is_within_one_degree(bearing_deg, distance_m):
    d = _default().detect(_can_image(math.radians(bearing_deg), distance_m), K)
    assert d.found
    assert math.degrees(d.bearing_rad) == pytest.approx(bearing_deg, abs=1.0)
    # Positive bearing: the can is left of the image centre.
    assert (d.u_px < (W - 1) / 2.0) == (bearing_deg > 0.0) or bearing_deg == 0.0
    assert d.distance_m == pytest.approx(distance_m, rel=0.25)
    assert 0.2 <= d.confidence <= 1.0


def test_distance_follows_the_apparent_height_and_the_ray_points_at_the_can():
    near = _default().detect(_can_image(math.radians(10.0), 0.6), K)
    far = _default().detect(_can_image(math.radians(10.0), 2.4), K)
    assert near.size_px > 3.0 * far.size_px
    assert near.distance_m == pytest.approx(0.6, rel=0.05)
    p = near.point_optical_m()
    # Optical frame: x right (the can is left: x < 0), z forward, length = the distance.
    assert p[0] < 0.0 < p[2]
    assert np.linalg.norm(p) == pytest.approx(near.distance_m)
    assert math.degrees(math.atan2(-p[0], p[2])) == pytest.approx(10.0, abs=1.0)
    # And back, as a node reading target_node's PointStamped does.
    back = Detection.from_point_optical(p, confidence=near.confidence)
    assert back.found and back.distance_m == pytest.approx(near.distance_m)
    assert back.bearing_rad == pytest.approx(near.bearing_rad)
    assert back.elevation_rad == pytest.approx(near.elevation_rad)
    with pytest.raises(ValueError, match='finite and not zero'):
        Detection.from_point_optical((0.0, 0.0, 0.0))


def test_pixel_angles_take_a_flat_k_or_a_3x3_and_reject_an_uncalibrated_one():
    b, e = pixel_angles(0.0, 0.0, K)
    assert b > 0.0 and e > 0.0     # top-left corner: left of and above the axis
    assert math.degrees(b) == pytest.approx(57.8 / 2.0, abs=0.3)
    assert pixel_angles(0.0, 0.0, np.array(K).reshape(3, 3)) == (b, e)
    with pytest.raises(ValueError, match='not calibrated'):
        pixel_angles(1.0, 1.0, [0.0] * 9)
    with pytest.raises(ValueError, match='9 numbers'):
        pixel_angles(1.0, 1.0, [1.0, 2.0])


def test_no_target_is_a_miss_and_so_is_a_speck():
    assert _default().detect(_floor(), K) == NOT_FOUND
    assert not NOT_FOUND.found and math.isnan(NOT_FOUND.bearing_rad)
    img = _floor()
    img[50:52, 30:31] = RED          # 2 px: below min_area_px
    assert not _default().detect(img, K).found


def test_distractors_of_other_colours_are_ignored():
    img = _floor()
    for i, colour in enumerate([(20, 160, 40), (40, 80, 220), (230, 220, 30), (240, 240, 240),
                                (30, 180, 180), (60, 60, 60)]):
        x = 5 + 25 * i
        img[40:90, x:x + 18] = colour        # bigger than the can
    assert not _default().detect(img, K).found
    img = _can_image(math.radians(-12.0), 2.5, img=img)
    d = _default().detect(img, K)
    assert d.found and math.degrees(d.bearing_rad) == pytest.approx(-12.0, abs=1.0)


def test_red_wraps_through_hue_zero_and_bgr_images_are_read_as_bgr():
    det = _default()
    for rgb in [(200, 10, 25), (200, 25, 10)]:     # hue just below 180 and just above 0
        hsv = cv2.cvtColor(np.uint8([[rgb]]), cv2.COLOR_RGB2HSV)[0, 0]
        assert hsv[0] > 170 or hsv[0] < 8
        assert det.detect(_can_image(0.1, 1.0, colour=rgb), K).found
    img = _can_image(0.1, 1.0)
    assert det.detect(img, K, bgr=False).found
    assert not det.detect(img, K, bgr=True).found     # read as BGR, the can is blue


def test_the_largest_red_blob_wins():
    img = _can_image(math.radians(20.0), 3.0)
    img = _can_image(math.radians(-20.0), 1.0, img=img)
    d = _default().detect(img, K)
    assert math.degrees(d.bearing_rad) == pytest.approx(-20.0, abs=1.0)


def test_a_can_cut_by_the_image_top_and_bottom_takes_its_range_from_the_width():
    img = _can_image(0.0, 0.12)     # taller than the image
    d = _default().detect(img, K)
    assert d.found and d.bbox[1] == 0 and d.bbox[3] == H
    assert d.distance_m == pytest.approx(0.12, rel=0.1)
    # Nearer still and off to the side: a sliver cut by the image's edge is not taken for
    # a far can (the cut height bounds the range).
    img = _floor()
    img[:, :6] = RED
    d = _default().detect(img, K)
    assert d.found and d.distance_m * math.cos(d.bearing_rad) <= FX * 0.115 / H * 1.01


def test_bad_yaml_names_the_file_field_value_and_range(tmp_path):
    cases = {'hue_range: [170, 200]\n': r'hue_range = \[170, 200\] is not allowed: it must be '
             r'two integers \[low, high\], each in \[0, 179\]',
             'saturation_range: [200, 100]\n': 'low <= high',
             'min_area_px: 0\n': r'min_area_px = 0 is not allowed: it must be an integer in '
             r'\[1, ',
             'target_height_m: -0.1\n': r'target_height_m = -0.1 is not allowed: it must be in '
             r'\(0, 100\] m',
             'kind: laser\n': "kind = 'laser' is not allowed: it must be one of 'color', "
             "'aruco'",
             'hue: [1, 2]\n': r"\['hue'\] are not ColorParams fields",
             '- 1\n- 2\n': 'expected a mapping',
             'hue_range: [1, 2\n': 'not YAML'}
    for i, (text, message) in enumerate(cases.items()):
        path = tmp_path / f'bad{i}.yaml'
        path.write_text(text)
        with pytest.raises(ValueError, match=message) as info:
            load_detector(str(path))
        assert str(path) in str(info.value)
    with pytest.raises(FileNotFoundError):
        load_detector(str(tmp_path / 'missing.yaml'))
    with pytest.raises(ValueError, match='min_confidence'):
        ColorParams(min_confidence=1.5)


def test_the_picker_writes_a_range_that_finds_the_target_and_not_the_floor(tmp_path, capsys):
    img = _can_image(math.radians(8.0), 0.8, colour=(190, 20, 12))
    d = _default().detect(img, K)
    x, y, w, h = d.bbox
    path = tmp_path / 'frame.png'
    cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    out = tmp_path / 'picked.yaml'
    assert pick_main([str(path), '--roi', f'{x + 1},{y + 1},{w - 2},{h - 2}',
                      '--out', str(out)]) == 0
    picked = load_detector(str(out))
    got = picked.detect(img, K)
    assert got.found and math.degrees(got.bearing_rad) == pytest.approx(8.0, abs=1.0)
    assert not picked.detect(_floor(), K).found
    with pytest.raises(SystemExit) as info:
        pick_main([str(path), '--roi', '150,110,20,20'])    # outside the image
    assert info.value.code == 2
    assert 'outside' in capsys.readouterr().err


def test_hsv_range_of_a_red_cluster_wraps():
    px = np.array([[178, 200, 150], [179, 210, 160], [1, 220, 170], [2, 230, 180]])
    hue, sat, val = hsv_range(px, percentile=0.0)
    assert hue[0] > hue[1]          # wraps: [~174, ~6]
    assert hue[0] >= 170 and hue[1] <= 8
    assert sat[0] <= 200 <= 230 <= sat[1]


def test_the_detector_reads_rendered_frames_within_one_degree():
    pytest.importorskip('pybullet')
    from snake_sim.physics.params import SimParams
    from snake_sim.physics.seek_scene import (build_seek_scene, fixed_layout,
                                              random_distractors, target_bearing_rad)
    from snake_sim.physics.sim import SnakeSim
    from snake_sim.messages import camera_info_matrices
    rng = np.random.default_rng(4)
    for distance, bearing_deg, heading in [(2.0, 18.0, 0.3), (3.5, -22.0, -2.0),
                                           (1.0, 5.0, 1.0)]:
        layout = fixed_layout(distance, math.radians(bearing_deg), start=(0.5, -1.0, heading))
        layout = fixed_layout(distance, math.radians(bearing_deg),
                              random_distractors(rng, layout.can_start_frame, 6),
                              start=(0.5, -1.0, heading))
        sp = layout.sim_params(SimParams(n_segments=3))
        with SnakeSim(sp) as sim:
            build_seek_scene(sim.client, layout)
            img = sim.render_camera()
            k = camera_info_matrices(sp.camera_width_px, sp.camera_height_px,
                                     sp.camera_hfov_rad)[0]
            d = _default().detect(img, k)
            truth = math.degrees(target_bearing_rad(sim, layout.can_xy))
        assert truth == pytest.approx(bearing_deg, abs=0.5)
        assert d.found
        assert math.degrees(d.bearing_rad) == pytest.approx(truth, abs=1.0)
        assert d.distance_m == pytest.approx(distance - 0.033, rel=0.2)


def marker_image(marker_id, side_px):
    """Return a DICT_4X4_50 marker image, with OpenCV 4.7's or 4.6's function."""
    aruco = cv2.aruco
    dictionary = aruco.getPredefinedDictionary(aruco.DICT_4X4_50)
    if hasattr(aruco, 'generateImageMarker'):
        return aruco.generateImageMarker(dictionary, marker_id, side_px)
    return aruco.drawMarker(dictionary, marker_id, side_px)


@pytest.mark.skipif(not detector.aruco_available(),
                    reason='this OpenCV has no cv2.aruco (no contrib modules)')
def test_aruco_marker_bearing_and_distance():
    from snake_seek.detector import ArucoDetector, ArucoParams
    side_px = 40
    marker = marker_image(7, side_px)
    img = np.full((H, W, 3), 255, np.uint8)
    u0, v0 = 30, 35      # the marker's top-left corner, px (white border around it)
    img[v0:v0 + side_px, u0:u0 + side_px] = marker[:, :, None]
    length = 0.1
    det = ArucoDetector(ArucoParams(marker_id=7, marker_length_m=length))
    d = det.detect(img, K)
    assert d.found and d.kind == 'aruco'
    u = u0 + side_px / 2.0 - 0.5
    expected = math.degrees(math.atan(((W - 1) / 2.0 - u) / FX))
    assert math.degrees(d.bearing_rad) == pytest.approx(expected, abs=1.0)
    depth = FX * length / side_px
    assert d.distance_m == pytest.approx(depth / math.cos(d.bearing_rad)
                                         / math.cos(d.elevation_rad), rel=0.1)
    assert not ArucoDetector(ArucoParams(marker_id=8)).detect(img, K).found
    assert not det.detect(np.full((H, W, 3), 255, np.uint8), K).found


def test_the_packaged_aruco_config_loads_where_opencv_has_aruco():
    path = config_path('seek/aruco_marker.yaml')
    if detector.aruco_available():
        det = load_detector(path)
        assert det.kind == 'aruco' and det.params.marker_length_m == 0.10
    else:
        with pytest.raises(RuntimeError, match='OpenCV 4.7 or later, or 4.6 with the contrib'):
            load_detector(path)


@pytest.mark.skipif(not hasattr(getattr(cv2, 'aruco', None), 'detectMarkers')
                    or hasattr(cv2.aruco, 'ArucoDetector'),
                    reason='OpenCV 4.6 API only (make test-compat: opencv-contrib 4.6, as '
                           "Ubuntu 24.04's python3-opencv)")
def test_opencv_4_6_finds_the_marker_through_detect_markers(monkeypatch):
    # Ubuntu 24.04's OpenCV: no ArucoDetector; the target must still be found, through the
    # 4.6 functions (and not through some other path), so count the calls.
    from snake_seek.detector import ArucoDetector, ArucoParams
    calls = []
    real = cv2.aruco.detectMarkers
    monkeypatch.setattr(cv2.aruco, 'detectMarkers',
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    img = np.full((H, W, 3), 255, np.uint8)
    img[35:75, 30:70] = marker_image(7, 40)[:, :, None]
    d = ArucoDetector(ArucoParams(marker_id=7)).detect(img, K)
    assert d.found and d.kind == 'aruco' and calls == [1]
    assert d.u_px == pytest.approx(49.5, abs=1.0) and d.v_px == pytest.approx(54.5, abs=1.0)


def test_aruco_without_the_module_fails_loud(monkeypatch):
    from snake_seek.detector import ArucoDetector
    monkeypatch.setattr(detector, 'aruco_available', lambda: False)
    with pytest.raises(RuntimeError, match='has no cv2.aruco.*OpenCV 4.7 or later'):
        ArucoDetector()
