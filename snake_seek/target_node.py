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
target_node: head_camera/image_raw + camera_info -> the target's point and a debug image.

A thin node around snake_seek.detector: each image (rgb8, bgr8, rgba8, bgra8 or mono8, any
row padding) is run through the detector configured by `detector_config` with the latest
camera_info's K; when the target is found, geometry_msgs/PointStamped on `target`: the unit
ray to it in the camera's optical frame (x right, y down, z forward) times its estimated
distance, frame_id and stamp those of the image. Every image also gives an annotated copy on
head_camera/target_image (when someone subscribes), and /diagnostics says how many frames
came and how many had the target. No detection before a valid camera_info has come (a
throttled warning says so), none for an encoding it does not read (a throttled warning
names it). Images and camera_info use the sensor-data QoS, as sim_node publishes them.
Topics, parameters and tuning: docs/seek.md.
"""

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from snake_common.callback_guard import CallbackGuard
from snake_common.diagnostics import diagnostic_array
from snake_common.node_support import check_file, FieldParameters, OutputCheck
from snake_common.node_support import ParameterFlow, run_node
from snake_common.resources import resolve
from snake_seek.detector import camera_matrix, draw_detection, KINDS, load_detector
from snake_seek.detector import make_detector
from snake_seek.images import array_to_image_fields, image_to_array, UnsupportedEncoding
from snake_seek.node_settings import TargetNodeSettings

WARN_THROTTLE_S = 2.0
# Images that come this long before the first camera_info are not warned about: a camera
# (sim_node too) publishes the image just before its camera_info, s.
CAMERA_INFO_GRACE_S = 1.0
DEFAULT_CONFIG = {'color': 'seek/red_can.yaml'}   # kind -> packaged config ('' = defaults)
# Per diagnostics period: images received, searched (camera_info and encoding fine), with
# the target, and the detector's time on them, s.
_PERIOD = {'frames': 0, 'searched': 0, 'found': 0, 'detect_s': 0.0, 'detect_max_s': 0.0}


def make_target_detector(kind, config_path):
    """
    Return the detector of kind ('color' or 'aruco') configured by config_path.

    config_path '' = the packaged one (config/seek/red_can.yaml for color; ArucoParams'
    defaults for aruco). A file whose 'kind' differs from kind is refused (ValueError naming
    both), so a colour file is never read as an ArUco one.
    """
    if kind not in KINDS:
        raise ValueError(f'kind = {kind!r} is not allowed: expected one of '
                         + ', '.join(KINDS))
    if not config_path and kind not in DEFAULT_CONFIG:
        return make_detector(kind)
    path = resolve(config_path, DEFAULT_CONFIG.get(kind, ''))
    # One line naming the file for a directory, a non-UTF-8 file or a YAML error too.
    det = check_file('detector_config', path, load_detector)
    if det.kind != kind:
        raise ValueError(f'detector_config = {path!r} configures a {det.kind!r} target but '
                         f"kind = {kind!r} (set 'kind: {kind}' in the file, or kind:={det.kind})")
    return det


class TargetNode(Node):
    """Finds the target in each head-camera image; publishes its point and a debug image."""

    def __init__(self, **kwargs):
        """Declare parameters, build the detector (ValueError names a bad one), wire topics."""
        super().__init__('target_node', **kwargs)
        # Declared from the field metadata (snake_seek.node_settings, snake_common.fields).
        self._fields = FieldParameters(self)
        self._fields.declare(TargetNodeSettings)
        self._settings = TargetNodeSettings(**self._fields.values(TargetNodeSettings))
        # publish_debug_image is live: the settings object follows an accepted set.
        ParameterFlow(self, self._fields, lambda values: TargetNodeSettings(
            **self._fields.values(TargetNodeSettings, values)), self._apply_settings)
        self._outputs = OutputCheck(self)
        kind, config = self._settings.kind, self._settings.detector_config
        try:
            self.detector = make_target_detector(kind, config)
        except RuntimeError as e:      # aruco on an OpenCV without it
            raise ValueError(f'kind = {kind!r}: {e}') from None
        self._k = None
        self._info_size = (0, 0)     # CameraInfo's width and height; (0, 0): none yet
        self._waiting_since_ns = None    # steady clock: first image without camera_info
        self.frames = 0
        self.found = 0
        self._period = dict(_PERIOD)
        self._last_problem = ''

        guard = self._guard = CallbackGuard(self.get_logger())
        self._pub_target = self.create_publisher(PointStamped, 'target', 10)
        self._pub_debug = self.create_publisher(Image, 'head_camera/target_image',
                                                qos_profile_sensor_data)
        self._pub_diag = self.create_publisher(
            DiagnosticArray, '/diagnostics',
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(CameraInfo, 'head_camera/camera_info',
                                 guard.wrap(self._on_camera_info, 'camera_info'),
                                 qos_profile_sensor_data)
        self.create_subscription(Image, 'head_camera/image_raw',
                                 guard.wrap(self._on_image, 'image_raw'),
                                 qos_profile_sensor_data)
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_timer = self.create_timer(
            1.0 / self._settings.diagnostics_rate_hz,
            guard.wrap(self._publish_diagnostics, 'diagnostics'), clock=self._wall)
        self.get_logger().info(
            f'target_node: {self.detector.kind} target'
            + (f' from {config}' if config else ' (packaged config)')
            + f'; {self.resolve_topic_name("head_camera/image_raw")} -> '
            f'{self.resolve_topic_name("target")}')

    # -- callbacks --------------------------------------------------------------------------

    def _apply_settings(self, settings, _names):
        self._settings = settings

    def _on_camera_info(self, msg):
        try:
            k = camera_matrix(list(msg.k))
        except ValueError as e:
            self._k = None
            self._last_problem = f'camera_info refused: {e}'
            self.get_logger().warning(f'head_camera/camera_info ignored: {e}; no detection '
                                      'until a valid one comes',
                                      throttle_duration_sec=WARN_THROTTLE_S)
            return
        self._k = k
        self._info_size = (int(msg.width), int(msg.height))
        self._waiting_since_ns = None

    def _on_image(self, msg):
        self.frames += 1
        self._period['frames'] += 1
        if self._k is None:
            self._last_problem = 'no valid camera_info yet'
            now_ns = self._wall.now().nanoseconds
            if self._waiting_since_ns is None:
                self._waiting_since_ns = now_ns
            if now_ns - self._waiting_since_ns < CAMERA_INFO_GRACE_S * 1e9:
                return
            self.get_logger().warning(
                f'no valid {self.resolve_topic_name("head_camera/camera_info")} yet: the '
                'target needs the intrinsics K, images are not searched until it comes',
                throttle_duration_sec=WARN_THROTTLE_S)
            return
        try:
            image, bgr = image_to_array(msg.encoding, msg.height, msg.width, msg.step,
                                        msg.data)
        except UnsupportedEncoding as e:
            self._last_problem = str(e)
            self.get_logger().warning(f'head_camera/image_raw ignored: {e}',
                                      throttle_duration_sec=WARN_THROTTLE_S)
            return
        except ValueError as e:
            self._last_problem = f'bad image: {e}'
            self.get_logger().warning(f'head_camera/image_raw ignored ({msg.encoding}, '
                                      f'{msg.width} x {msg.height}): {e}',
                                      throttle_duration_sec=WARN_THROTTLE_S)
            return
        w, h = self._info_size
        if (w, h) != (0, 0) and (w, h) != (msg.width, msg.height):
            self._last_problem = 'camera_info size differs from the image'
            self.get_logger().warning(
                f'head_camera/camera_info is for {w} x {h} px but the image is '
                f'{msg.width} x {msg.height}: its K does not apply; image ignored',
                throttle_duration_sec=WARN_THROTTLE_S)
            return
        t0 = time.perf_counter()
        detection = self.detector.detect(image, self._k, bgr=bgr)
        dt = time.perf_counter() - t0
        self._period['searched'] += 1
        self._period['detect_s'] += dt
        self._period['detect_max_s'] = max(self._period['detect_max_s'], dt)
        self._last_problem = ''
        if detection.found:
            self.found += 1
            self._period['found'] += 1
            out = PointStamped()
            out.header = msg.header
            out.point.x, out.point.y, out.point.z = (
                float(v) for v in detection.point_optical_m())
            if self._outputs.finite('target', 'xyz', (out.point.x, out.point.y, out.point.z)):
                self._pub_target.publish(out)
        if (self._settings.publish_debug_image
                and self._pub_debug.get_subscription_count() > 0):
            self._publish_debug(msg.header, draw_detection(image, detection), bgr)

    def _publish_debug(self, header, image, bgr):
        out = Image()
        out.header = header
        out.encoding, out.height, out.width, out.step, data = array_to_image_fields(image, bgr)
        out.is_bigendian = 0
        out.data = data
        self._pub_debug.publish(out)

    def _publish_diagnostics(self):
        p = self._period
        if p['frames'] == 0:
            level, message = 'warn', 'no images'
        elif self._last_problem:
            level, message = 'warn', self._last_problem
        elif p['found'] == 0:
            level, message = 'ok', 'no target in view'
        else:
            level, message = 'ok', 'target in view'
        searched = p['searched']
        values = {
            'kind': self.detector.kind,
            'camera_info': 'yes' if self._k is not None else 'no',
            'frames': str(self.frames), 'frames_with_target': str(self.found),
            'frames_in_period': str(p['frames']),
            'detection_rate': f'{p["found"] / searched:.2f}' if searched else 'none',
            'detect_ms_mean': f'{1e3 * p["detect_s"] / searched:.2f}' if searched else 'none',
            'detect_ms_max': f'{1e3 * p["detect_max_s"]:.2f}',
        }
        self._pub_diag.publish(diagnostic_array(
            self.get_clock().now().to_msg(), self.get_name(), 'target detector', 'head_camera',
            level, message, values))
        self._period = dict(_PERIOD)


def main(args=None):
    """Run target_node until Ctrl-C or shutdown; returns 1 on a bad parameter."""
    return run_node(TargetNode, 'target_node', args, failure='invalid detector')


if __name__ == '__main__':
    raise SystemExit(main())
