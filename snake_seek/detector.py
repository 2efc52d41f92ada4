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
Find a target in a camera image: its bearing, elevation, size, distance and confidence.

    from snake_seek.detector import load_detector
    det = load_detector('config/seek/red_can.yaml')    # a ColorDetector (or ArucoDetector)
    d = det.detect(rgb, k)        # rgb: (H, W, 3) uint8; k: CameraInfo.k (9 values) or 3x3
    if d.found:
        d.bearing_rad, d.distance_m, d.point_optical_m()

Pure: numpy and OpenCV, no rclpy, no clock. Angles come from the camera intrinsics K
(sensor_msgs/CameraInfo.k, row-major): bearing_rad is positive for a target LEFT of the
optical axis (the robot must yaw positive, counter-clockwise, to face it), elevation_rad
positive above it. The optical frame is the ROS one: x right, y down, z forward.

ColorDetector: an HSV range (the hue range may wrap through 0, as red does), a morphological
opening and closing, the largest blob; distance from the target's known height (its width
where the blob touches the top or bottom of the image). ArucoDetector: one ArUco marker of
known side (cv2.aruco.ArucoDetector on OpenCV 4.7 or later, cv2.aruco.detectMarkers on
4.6 with the contrib modules, as Ubuntu 24.04's python3-opencv; aruco_available() says
whether this OpenCV has ArUco). Configuration: a YAML file of the parameter fields plus 'kind'
(color or aruco), e.g. config/seek/red_can.yaml; errors name the file, field, value and
allowed range.
"""

import dataclasses
import math
import typing

import cv2

import numpy as np

from snake_common.validation import in_range, one_of

KINDS = ('color', 'aruco')
HUE_MAX = 179          # OpenCV's 8-bit hue is degrees / 2: 0 .. 179
CHANNEL_MAX = 255
ARUCO_DICTIONARIES = tuple(f'DICT_{n}X{n}_{k}' for n in (4, 5, 6, 7)
                           for k in (50, 100, 250, 1000)) + (
    'DICT_ARUCO_ORIGINAL', 'DICT_APRILTAG_16h5', 'DICT_APRILTAG_25h9', 'DICT_APRILTAG_36h10',
    'DICT_APRILTAG_36h11')


@dataclasses.dataclass(frozen=True)
class Detection:
    """
    One detection result; found=False means no target in the image (the rest is NaN / 0).

    bearing_rad: horizontal angle of the target from the optical axis, positive LEFT (yaw
    positive to face it); elevation_rad: vertical angle, positive above the axis; size_px:
    the apparent size used for the distance (the blob's height, or its width where the
    height is clipped and the width gives the nearer range; a marker's mean side), px;
    distance_m: the estimated range along the ray to the target's near side (colour) or the
    marker's centre (ArUco), m; confidence: 0 .. 1; u_px, v_px: the target's image point
    (the blob's centroid, the marker's centre), px; bbox: (x, y, w, h) px, () when not
    found; kind: 'color' or 'aruco'.
    """

    found: bool
    bearing_rad: float = math.nan
    elevation_rad: float = math.nan
    size_px: float = 0.0
    distance_m: float = math.nan
    confidence: float = 0.0
    u_px: float = math.nan
    v_px: float = math.nan
    bbox: tuple = ()
    kind: str = 'color'

    def ray_optical(self):
        """Return the unit ray to the target in the optical frame (x right, y down, z fwd)."""
        return angles_to_ray(self.bearing_rad, self.elevation_rad)

    def point_optical_m(self):
        """Return the target's point in the optical frame, m: the unit ray times distance_m."""
        return self.ray_optical() * self.distance_m

    @classmethod
    def from_point_optical(cls, point_m, confidence=1.0, kind='color'):
        """
        Return the Detection of a point in the optical frame (x right, y down, z forward), m.

        The inverse of point_optical_m (a PointStamped from target_node back to a bearing and
        a distance); pixel fields stay NaN. Raises ValueError for a non-finite or zero point.
        """
        x, y, z = (float(v) for v in point_m)
        r = math.sqrt(x * x + y * y + z * z)
        if not math.isfinite(r) or r <= 0.0:
            raise ValueError(f'point = {(x, y, z)!r} is not allowed: it must be finite and '
                             'not zero')
        return cls(True, math.atan2(-x, z), math.atan2(-y, math.hypot(x, z)), 0.0, r,
                   float(confidence), kind=kind)


NOT_FOUND = Detection(False)


K_FOCAL_RANGE_PX = (1e-3, 1e8)      # fx, fy of any camera, px
K_OFFSET_MAX_PX = 1e8               # |skew|, |cx|, |cy|, px


def camera_matrix(k):
    """
    Return K as a 3x3 float array from 9 values (CameraInfo.k, row-major) or a 3x3 array.

    Raises ValueError unless K is finite with fx, fy > 0 and K[2] = (0, 0, 1).
    """
    try:
        m = np.asarray(k, dtype=float).reshape(3, 3)
    except (TypeError, ValueError):
        raise ValueError(f'k = {k!r} is not allowed: it must be 9 numbers (CameraInfo.k, '
                         'row-major) or a 3x3 matrix') from None
    if not np.all(np.isfinite(m)) or m[0, 0] <= 0.0 or m[1, 1] <= 0.0 or not np.allclose(
            m[2], (0.0, 0.0, 1.0)):
        raise ValueError(f'k = {m.ravel().tolist()} is not allowed: it must be finite with '
                         'fx = k[0] > 0, fy = k[4] > 0 and last row (0, 0, 1) (an all-zero '
                         'k means the camera is not calibrated)')
    # Finite is not enough: fx = 1e-300 makes every ray overflow. No camera has a focal
    # length or principal point outside these (px), so the arithmetic on them stays finite.
    f_lo, f_hi = K_FOCAL_RANGE_PX
    if not (f_lo <= m[0, 0] <= f_hi and f_lo <= m[1, 1] <= f_hi) or \
            np.abs(m[:2, 1:]).max() > K_OFFSET_MAX_PX:
        raise ValueError(f'k = {m.ravel().tolist()} is not allowed: fx = k[0] and fy = k[4] '
                         f'must be in [{f_lo:g}, {f_hi:g}] px and |k[1]|, |k[2]|, |k[5]| at '
                         f'most {K_OFFSET_MAX_PX:g} px')
    return m


def pixel_angles(u_px, v_px, k):
    """
    Return (bearing_rad, elevation_rad) of image point (u, v) px through intrinsics k.

    bearing positive left of the optical axis, elevation positive above it.
    """
    m = camera_matrix(k)
    y = (v_px - m[1, 2]) / m[1, 1]
    x = (u_px - m[0, 2] - m[0, 1] * y) / m[0, 0]
    return math.atan2(-x, 1.0), math.atan2(-y, math.hypot(x, 1.0))


def angles_to_ray(bearing_rad, elevation_rad):
    """Return the unit ray (optical frame: x right, y down, z forward) of the two angles."""
    ce = math.cos(elevation_rad)
    return np.array([-math.sin(bearing_rad) * ce, -math.sin(elevation_rad),
                     math.cos(bearing_rad) * ce])


def _range_from_depth(depth_m, bearing_rad, elevation_rad):
    # A depth along the optical axis, as the pinhole gives it, to a range along the ray.
    return depth_m / (math.cos(bearing_rad) * math.cos(elevation_rad))


def _int_pair(field, value, low, high, ordered):
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ValueError(f'{field} = {value!r} is not allowed: it must be two integers '
                         f'[low, high], each in [{low}, {high}]') from None
    ok = all(isinstance(x, (int, np.integer)) and not isinstance(x, bool) and low <= x <= high
             for x in (a, b))
    if not ok or (ordered and a > b):
        order = ' with low <= high' if ordered else ''
        raise ValueError(f'{field} = {list(value)!r} is not allowed: it must be two integers '
                         f'[low, high], each in [{low}, {high}]{order}')
    return int(a), int(b)


def _int_in(field, value, low, high, unit=''):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not (
            low <= value <= high):
        suffix = f' {unit}' if unit else ''
        raise ValueError(f'{field} = {value!r} is not allowed: it must be an integer in '
                         f'[{low}, {high}]{suffix}')
    return int(value)


@dataclasses.dataclass(frozen=True)
class ColorParams:
    """
    A colour target: HSV ranges, its real size and the blob filter.

    hue_range: [low, high] in OpenCV hue (degrees / 2, 0 .. 179); low > high wraps through
    0 (red: [170, 8] is 170 .. 179 and 0 .. 8). saturation_range, value_range: [low, high],
    0 .. 255. target_height_m, target_width_m: the target's real size (a drink can: 0.115 by
    0.066 m). min_area_px: smaller blobs are ignored. open_px, close_px: the square kernels
    of the morphological opening (removes specks; 0 or 1 = none, keep it below the far
    target's width in px) and closing (fills holes), px. min_confidence: a blob below this
    confidence is not a detection.
    """

    hue_range: tuple = (170, 8)
    saturation_range: tuple = (120, 255)
    value_range: tuple = (50, 255)
    target_height_m: float = 0.115
    target_width_m: float = 0.066
    min_area_px: int = 4
    open_px: int = 0
    close_px: int = 3
    min_confidence: float = 0.2

    def __post_init__(self):
        object.__setattr__(self, 'hue_range',
                           _int_pair('hue_range', self.hue_range, 0, HUE_MAX, False))
        object.__setattr__(self, 'saturation_range', _int_pair(
            'saturation_range', self.saturation_range, 0, CHANNEL_MAX, True))
        object.__setattr__(self, 'value_range',
                           _int_pair('value_range', self.value_range, 0, CHANNEL_MAX, True))
        in_range('target_height_m', self.target_height_m, 0.0, 100.0, low_open=True, unit='m')
        in_range('target_width_m', self.target_width_m, 0.0, 100.0, low_open=True, unit='m')
        _int_in('min_area_px', self.min_area_px, 1, 10 ** 7, 'px')
        _int_in('open_px', self.open_px, 0, 31, 'px')
        _int_in('close_px', self.close_px, 0, 31, 'px')
        in_range('min_confidence', self.min_confidence, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class ArucoParams:
    """
    An ArUco marker target.

    dictionary: an OpenCV predefined dictionary name (e.g. DICT_4X4_50); marker_id: the
    marker to follow, -1 for any (the largest seen); marker_length_m: its black square's
    side, m.
    """

    dictionary: str = 'DICT_4X4_50'
    marker_id: int = -1
    marker_length_m: float = 0.10

    def __post_init__(self):
        one_of('dictionary', self.dictionary, ARUCO_DICTIONARIES)
        _int_in('marker_id', self.marker_id, -1, 999999)
        in_range('marker_length_m', self.marker_length_m, 0.0, 100.0, low_open=True, unit='m')


def _image(image, bgr):
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f'image: expected (H, W, 3) uint8, got {img.shape} {img.dtype}')
    return img, (cv2.COLOR_BGR2HSV if bgr else cv2.COLOR_RGB2HSV)


class ColorDetector:
    """The largest blob within an HSV range (pure: call detect(image, k) per frame)."""

    kind = 'color'

    def __init__(self, params=None):
        """params: a ColorParams (default: the red can)."""
        self.params = params if params is not None else ColorParams()
        p = self.params
        h0, h1 = p.hue_range
        s0, s1 = p.saturation_range
        v0, v1 = p.value_range
        if h0 <= h1:
            ranges = [((h0, s0, v0), (h1, s1, v1))]
        else:   # wraps through 0
            ranges = [((h0, s0, v0), (HUE_MAX, s1, v1)), ((0, s0, v0), (h1, s1, v1))]
        self._ranges = [(np.array(lo, np.uint8), np.array(hi, np.uint8)) for lo, hi in ranges]
        self._open = (np.ones((p.open_px, p.open_px), np.uint8) if p.open_px > 1 else None)
        self._close = (np.ones((p.close_px, p.close_px), np.uint8) if p.close_px > 1
                       else None)

    @classmethod
    def from_yaml(cls, path):
        """Return the detector configured by a YAML file (kind: color)."""
        det = load_detector(path)
        if not isinstance(det, cls):
            raise ValueError(f'{path}: kind = {det.kind!r}, expected {cls.kind!r}')
        return det

    def mask(self, image, *, bgr=False):
        """Return the in-range pixels as a uint8 image (255 = in range), opened and closed."""
        img, code = _image(image, bgr)
        hsv = cv2.cvtColor(img, code)
        lo, hi = self._ranges[0]
        mask = cv2.inRange(hsv, lo, hi)
        for lo, hi in self._ranges[1:]:
            mask = cv2.bitwise_or(mask, cv2.inRange(hsv, lo, hi))
        if self._open is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        if self._close is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)
        return mask

    def detect(self, image, k, *, bgr=False):
        """
        Return the Detection of the largest in-range blob in image, or NOT_FOUND.

        image: (H, W, 3) uint8, RGB (bgr=True: BGR, e.g. a bgr8 Image); k: the intrinsics
        (CameraInfo.k, 9 values, or 3x3). Raises ValueError for a bad image or k.
        """
        m = camera_matrix(k)
        p = self.params
        mask = self.mask(image, bgr=bgr)
        n, _labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return NOT_FOUND
        areas = stats[1:, cv2.CC_STAT_AREA]
        best = int(np.argmax(areas)) + 1
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < p.min_area_px:
            return NOT_FOUND
        x, y, w, h = (int(stats[best, i]) for i in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP,
                                                    cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT))
        rows = mask.shape[0]
        u, v = float(centroids[best][0]), float(centroids[best][1])
        bearing, elevation = pixel_angles(u, v, m)
        # The height gives the range unless the image cuts it (too close, or tilted): then
        # the width does, but the width is cut too where the blob reaches a side, and each
        # cut size gives an upper bound of the depth: take the smaller.
        clipped = y == 0 or y + h >= rows
        by_height = float(m[1, 1] * p.target_height_m / h)
        if clipped:
            by_width = float(m[0, 0] * p.target_width_m / w)
            size, depth = (float(w), by_width) if by_width < by_height else (float(h),
                                                                             by_height)
        else:
            size, depth = float(h), by_height
        expected = p.target_height_m / p.target_width_m
        aspect = h / w
        shape = 1.0 if clipped else min(aspect, expected) / max(aspect, expected)
        fill = area / float(w * h)
        conf = min(1.0, area / (4.0 * p.min_area_px)) * (0.5 + 0.5 * fill) * (0.5 + 0.5 * shape)
        if conf < p.min_confidence:
            return NOT_FOUND
        return Detection(True, bearing, elevation, size,
                         _range_from_depth(depth, bearing, elevation), conf, u, v,
                         (x, y, w, h), 'color')


def aruco_available():
    """Return True if this OpenCV has an ArUco module (4.7's ArucoDetector or 4.6's API)."""
    return hasattr(cv2, 'aruco') and (hasattr(cv2.aruco, 'ArucoDetector')
                                      or hasattr(cv2.aruco, 'detectMarkers'))


def _aruco_detect(dictionary_name):
    """
    Return detect(gray) -> (corners, ids) for a predefined dictionary, on either ArUco API.

    OpenCV 4.7 and later: cv2.aruco.ArucoDetector. OpenCV 4.6 (Ubuntu 24.04's python3-opencv,
    with the contrib modules): the functions cv2.aruco.detectMarkers, Dictionary_get and
    DetectorParameters_create, which 4.7 replaced.
    """
    aruco: typing.Any = cv2.aruco    # 4.6's names are not in 4.7's stubs
    code = getattr(aruco, dictionary_name)
    if hasattr(aruco, 'ArucoDetector'):
        detector = aruco.ArucoDetector(aruco.getPredefinedDictionary(code),
                                       aruco.DetectorParameters())
        return lambda gray: detector.detectMarkers(gray)[:2]
    dictionary = aruco.Dictionary_get(code)
    parameters = aruco.DetectorParameters_create()
    return lambda gray: aruco.detectMarkers(gray, dictionary, parameters=parameters)[:2]


class ArucoDetector:
    """One ArUco marker of known size (OpenCV 4.6 or later with ArUco; aruco_available())."""

    kind = 'aruco'

    def __init__(self, params=None):
        """params: an ArucoParams. Raises RuntimeError where this OpenCV has no ArUco."""
        if not aruco_available():
            raise RuntimeError(f'OpenCV {cv2.__version__} has no cv2.aruco: the aruco target '
                               'needs OpenCV 4.7 or later, or 4.6 with the contrib modules '
                               "(Ubuntu's python3-opencv, opencv-contrib-python); use a "
                               'colour target instead')
        self.params = params if params is not None else ArucoParams()
        self._detect_markers = _aruco_detect(self.params.dictionary)
        half = self.params.marker_length_m / 2.0
        # ArUco's corner order: top-left, top-right, bottom-right, bottom-left.
        self._object = np.array([[-half, half, 0.0], [half, half, 0.0], [half, -half, 0.0],
                                 [-half, -half, 0.0]])

    def detect(self, image, k, *, bgr=False):
        """Return the Detection of the marker (the largest one if marker_id is -1)."""
        m = camera_matrix(k)
        img, _code = _image(image, bgr)
        gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY if bgr else cv2.COLOR_RGB2GRAY)
        corners, ids = self._detect_markers(gray)
        if ids is None or len(ids) == 0:
            return NOT_FOUND
        best, best_side = None, 0.0
        for c, i in zip(corners, ids.ravel()):
            if self.params.marker_id >= 0 and int(i) != self.params.marker_id:
                continue
            c = c.reshape(4, 2)
            side = float(np.mean(np.linalg.norm(c - np.roll(c, 1, axis=0), axis=1)))
            if side > best_side:
                best, best_side = c, side
        if best is None:
            return NOT_FOUND
        ok, _rvec, tvec = cv2.solvePnP(self._object, best.astype(np.float64), m, None,
                                       flags=cv2.SOLVEPNP_IPPE_SQUARE)
        u, v = (float(x) for x in best.mean(axis=0))
        bearing, elevation = pixel_angles(u, v, m)
        if ok:
            distance = float(np.linalg.norm(tvec))
        else:
            distance = _range_from_depth(m[0, 0] * self.params.marker_length_m / best_side,
                                         bearing, elevation)
        x0, y0 = np.floor(best.min(axis=0)).astype(int)
        x1, y1 = np.ceil(best.max(axis=0)).astype(int)
        return Detection(True, bearing, elevation, best_side, distance, 1.0, u, v,
                         (int(x0), int(y0), int(x1 - x0), int(y1 - y0)), 'aruco')


def make_detector(kind='color', **fields):
    """Return a detector of kind ('color' or 'aruco') with its parameter fields."""
    one_of('kind', kind, KINDS)
    if kind == 'color':
        return ColorDetector(ColorParams(**_known(ColorParams, fields)))
    return ArucoDetector(ArucoParams(**_known(ArucoParams, fields)))


def _known(cls, fields):
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(fields) - set(names))
    if unknown:
        raise ValueError(f'{unknown} are not {cls.__name__} fields: expected any of '
                         + ', '.join(names))
    return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


def load_detector(path):
    """
    Return the detector a YAML file configures: 'kind' (color, the default, or aruco).

    The other keys are ColorParams or ArucoParams fields. Raises ValueError naming the file,
    the field, the value and the allowed range; FileNotFoundError for a missing file.
    """
    import yaml
    with open(path) as f:
        try:
            doc = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise ValueError(f'{path}: not YAML: {e}') from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ValueError(f'{path}: expected a mapping of detector fields, got '
                         f'{type(doc).__name__}')
    fields = dict(doc)
    try:
        return make_detector(fields.pop('kind', 'color'), **fields)
    except ValueError as e:
        raise ValueError(f'{path}: {e}') from None


def draw_detection(image, detection, colour=(0, 255, 0)):
    """
    Return a copy of image (H, W, 3 uint8) with the detection drawn: box, centre, bearing.

    colour is in the image's channel order. A miss is marked 'no target'.
    """
    out = np.array(image, dtype=np.uint8, copy=True)
    font = cv2.FONT_HERSHEY_PLAIN
    bottom = out.shape[0] - 3     # text at the bottom: a video's label goes at the top
    if not detection.found:
        cv2.putText(out, 'no target', (2, bottom), font, 0.7, colour, 1, cv2.LINE_AA)
        return out
    x, y, w, h = detection.bbox
    cv2.rectangle(out, (x - 1, y - 1), (x + w, y + h), colour, 1)
    u, v = int(round(detection.u_px)), int(round(detection.v_px))
    cv2.drawMarker(out, (u, v), colour, cv2.MARKER_CROSS, 6, 1)
    text = f'{math.degrees(detection.bearing_rad):+.1f} deg {detection.distance_m:.2f} m'
    cv2.putText(out, text, (2, bottom), font, 0.7, colour, 1, cv2.LINE_AA)
    return out
