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
target_node in-process with real rclpy: synthetic Image + CameraInfo in, PointStamped out.

A red disc is drawn at a known pixel of a grey 160 x 120 image; the bearing of the published
point is checked against the pinhole truth (atan of the pixel offset over fx), in every
encoding the node reads, with padded rows. The failures a user meets are checked too: no
camera_info yet, an encoding it does not read, a NaN in K, a detector file of the wrong kind.
"""

import math
import pathlib

from builtin_interfaces.msg import Time
import cv2
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile
from sensor_msgs.msg import CameraInfo, Image
from snake_seek import detector
from snake_seek.detector import Detection
from snake_seek.target_node import TargetNode
from snake_sim.messages import camera_info_matrices

pytestmark = pytest.mark.ros

NS = 'snake'
RED_CAN_YAML = str(pathlib.Path(__file__).resolve().parents[1] / 'config' / 'seek' /
                   'red_can.yaml')
W, H = 160, 120
HFOV_RAD = 1.0088
K = camera_info_matrices(W, H, HFOV_RAD)[0]
FX, CX, CY = K[0], K[2], K[5]
FRAME = 'head_camera_optical_frame'
RED_RGB = (205, 15, 15)
GREY_RGB = (120, 120, 120)
PAD = 8      # bytes of padding after each row


def disc_rgb(u, v, radius=5):
    """Return a grey (H, W, 3) RGB image with a red disc centred at pixel (u, v)."""
    img = np.full((H, W, 3), GREY_RGB, np.uint8)
    cv2.circle(img, (u, v), radius, RED_RGB, -1)
    return img


def true_bearing_deg(u):
    """Return the pinhole truth of column u, deg: positive left of the optical axis."""
    return math.degrees(math.atan2(CX - u, FX))


def image_msg(rgb, encoding, stamp_s=12.5, pad=PAD):
    """Pack an RGB array as an Image of encoding, rows padded with pad bytes of junk."""
    if encoding == 'rgb8':
        px = rgb
    elif encoding == 'bgr8':
        px = rgb[:, :, ::-1]
    elif encoding == 'rgba8':
        px = np.dstack([rgb, np.full((H, W), 77, np.uint8)])
    elif encoding == 'bgra8':
        px = np.dstack([rgb[:, :, ::-1], np.full((H, W), 77, np.uint8)])
    elif encoding == 'mono8':
        px = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)[:, :, None]
    else:
        px = np.dstack([rgb, rgb[:, :, :1]])[:, :, :2]      # any two-byte format
    row = px.shape[1] * px.shape[2]
    # Junk bytes (255) after each row: read as pixels, they would shear the image.
    data = np.full((H, row + pad), 0, np.uint8)
    data[:, :row] = px.reshape(H, row)
    data[:, row:] = 255
    msg = Image()
    msg.header.stamp = Time(sec=int(stamp_s), nanosec=int(round((stamp_s % 1) * 1e9)))
    msg.header.frame_id = FRAME
    msg.height, msg.width = H, W
    msg.encoding = encoding
    msg.step = row + pad
    msg.data = data.tobytes()
    return msg


def info_msg(k=K, width=W, height=H):
    """Return a CameraInfo of intrinsics k for a width x height image."""
    msg = CameraInfo()
    msg.header.frame_id = FRAME
    msg.width, msg.height = width, height
    msg.k = [float(v) for v in k]
    return msg


class Rig:
    """A target_node under /snake with image and camera_info publishers and listeners."""

    def __init__(self, ros, **params):
        self.ros = ros
        self.logs = ros.listen(Log, '/rosout', QoSProfile(
            depth=200, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        params.setdefault('diagnostics_rate_hz', 5.0)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = ros.add(TargetNode(context=ros.context, namespace=NS,
                                       parameter_overrides=overrides))
        self.image = ros.publisher(Image, f'/{NS}/head_camera/image_raw',
                                   qos_profile_sensor_data)
        self.info = ros.publisher(CameraInfo, f'/{NS}/head_camera/camera_info',
                                  qos_profile_sensor_data)
        self.targets = ros.listen(PointStamped, f'/{NS}/target')
        self.debug = ros.listen(Image, f'/{NS}/head_camera/target_image',
                                qos_profile_sensor_data)
        self.diag = ros.listen(DiagnosticArray, '/diagnostics')
        assert ros.wait_for_subscribers(self.image)
        assert ros.wait_for_subscribers(self.info)
        assert ros.spin_until(lambda: self.node._pub_target.get_subscription_count() >= 1)
        assert ros.spin_until(lambda: self.node._pub_debug.get_subscription_count() >= 1)

    def send(self, msg, info=True, frames=3):
        """Publish camera_info (if info) and the image a few times (best effort QoS)."""
        for _ in range(frames):
            if info:
                self.info.publish(info_msg() if info is True else info)
                self.ros.spin_for(0.02)
            self.image.publish(msg)
            self.ros.spin_for(0.05)

    def warnings(self, text):
        return [m.msg for m in self.logs if m.name.endswith('target_node') and
                m.level >= Log.WARN and text in m.msg]


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8', 'rgba8', 'bgra8'])
@pytest.mark.parametrize('u, v', [(30, 70), (120, 45)])
def test_a_red_disc_gives_its_bearing_in_every_encoding(ros, encoding, u, v):
    rig = Rig(ros)
    rig.send(image_msg(disc_rgb(u, v), encoding, stamp_s=12.5))
    assert ros.spin_until(lambda: rig.targets, 3.0), 'no target published'
    msg = rig.targets[-1]
    assert msg.header.frame_id == FRAME
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500000000)
    d = Detection.from_point_optical((msg.point.x, msg.point.y, msg.point.z))
    assert math.degrees(d.bearing_rad) == pytest.approx(true_bearing_deg(u), abs=1.0)
    # Below the optical axis for v > cy (y down in the optical frame).
    assert (msg.point.y > 0.0) == (v > CY)
    assert 0.1 < d.distance_m < 20.0
    # The debug image: same size, the channel order of the input, the box drawn in it.
    assert ros.spin_until(lambda: rig.debug, 2.0)
    dbg = rig.debug[-1]
    assert (dbg.width, dbg.height, dbg.step) == (W, H, 3 * W)
    assert dbg.encoding == ('bgr8' if encoding.startswith('bgr') else 'rgb8')
    assert dbg.header.frame_id == FRAME
    px = np.frombuffer(bytes(dbg.data), np.uint8).reshape(H, W, 3)
    green = (0, 255, 0)
    assert np.any(np.all(px == green, axis=2)), 'nothing drawn on the debug image'
    assert not rig.warnings('')


def test_mono8_is_read_with_its_padding(ros):
    rig = Rig(ros)
    rgb = disc_rgb(40, 60)
    rig.send(image_msg(rgb, 'mono8'))
    assert ros.spin_until(lambda: rig.debug, 2.0)
    px = np.frombuffer(bytes(rig.debug[-1].data), np.uint8).reshape(H, W, 3)
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    # Far from the drawn text: the grey image itself, three equal channels.
    assert np.array_equal(px[60:, 100:, 0], grey[60:, 100:])
    assert np.array_equal(px[:, :, 0], px[:, :, 2])
    assert not rig.targets, 'a colour target in a grey image'
    assert not rig.warnings('')


@pytest.mark.skipif(not detector.aruco_available(),
                    reason='this OpenCV has no cv2.aruco (no contrib modules)')
def test_an_aruco_marker_in_a_mono8_image(ros, tmp_path):
    config = tmp_path / 'marker.yaml'
    config.write_text('kind: aruco\ndictionary: DICT_4X4_50\nmarker_id: 7\n'
                      'marker_length_m: 0.1\n')
    rig = Rig(ros, kind='aruco', detector_config=str(config))
    aruco = cv2.aruco
    side = 30
    draw = getattr(aruco, 'generateImageMarker', None) or aruco.drawMarker   # 4.7 or 4.6
    marker = draw(aruco.getPredefinedDictionary(aruco.DICT_4X4_50), 7, side)
    img = np.full((H, W, 3), 255, np.uint8)
    u0, v0 = 100, 40
    img[v0:v0 + side, u0:u0 + side] = marker[:, :, None]
    rig.send(image_msg(img, 'mono8'))
    assert ros.spin_until(lambda: rig.targets, 3.0)
    p = rig.targets[-1].point
    d = Detection.from_point_optical((p.x, p.y, p.z))
    assert math.degrees(d.bearing_rad) == pytest.approx(
        true_bearing_deg(u0 + side / 2.0 - 0.5), abs=1.0)
    assert d.distance_m == pytest.approx(FX * 0.1 / side / math.cos(d.bearing_rad)
                                         / math.cos(d.elevation_rad), rel=0.15)


def test_no_detection_until_camera_info_comes(ros):
    rig = Rig(ros)
    img = image_msg(disc_rgb(50, 60), 'rgb8')
    rig.send(img, info=False, frames=3)
    ros.spin_for(0.3)
    assert not rig.warnings('camera_info'), 'warned within the grace after the first image'
    rig.send(img, info=False, frames=16)      # 0.8 s more: past CAMERA_INFO_GRACE_S
    assert ros.spin_until(lambda: rig.warnings('camera_info'), 2.0)
    assert 'no valid /snake/head_camera/camera_info yet' in rig.warnings('camera_info')[0]
    assert not rig.targets
    # Throttled: nineteen images, one warning.
    assert len(rig.warnings('camera_info')) == 1
    rig.send(img)
    assert ros.spin_until(lambda: rig.targets, 3.0)


def test_an_unknown_encoding_is_refused_by_name(ros):
    rig = Rig(ros)
    rig.send(image_msg(disc_rgb(50, 60), 'yuv422'), frames=4)
    assert ros.spin_until(lambda: rig.warnings("'yuv422'"), 2.0)
    text = rig.warnings("'yuv422'")[0]
    assert 'rgb8, bgr8, rgba8, bgra8, mono8' in text
    assert len(rig.warnings("'yuv422'")) == 1
    assert not rig.targets


def test_a_nan_in_k_is_refused_and_nothing_is_detected(ros):
    rig = Rig(ros)
    k = list(K)
    k[0] = math.nan
    rig.send(image_msg(disc_rgb(50, 60), 'rgb8'), info=info_msg(k))
    assert ros.spin_until(lambda: rig.warnings('camera_info ignored'), 2.0)
    assert 'nan' in rig.warnings('camera_info ignored')[0]
    rig.ros.spin_for(0.3)
    assert not rig.targets


def test_camera_info_of_another_size_is_not_applied(ros):
    rig = Rig(ros)
    rig.send(image_msg(disc_rgb(50, 60), 'rgb8'), info=info_msg(width=320, height=240))
    assert ros.spin_until(lambda: rig.warnings('320 x 240'), 2.0)
    assert not rig.targets


def test_diagnostics_count_the_frames_and_the_detections(ros):
    rig = Rig(ros)
    rig.send(image_msg(disc_rgb(80, 60), 'rgb8'), frames=4)
    rig.send(image_msg(np.full((H, W, 3), GREY_RGB, np.uint8), 'rgb8'), frames=4)

    def values():
        for msg in reversed(rig.diag):
            for s in msg.status:
                if s.name.startswith('target_node'):
                    return {kv.key: kv.value for kv in s.values}
        return {}
    assert ros.spin_until(lambda: values().get('frames') == str(rig.node.frames) and
                          rig.node.frames >= 6, 3.0), values()
    got = values()
    assert got['camera_info'] == 'yes'
    assert 0 < int(got['frames_with_target']) < int(got['frames'])
    assert int(got['frames_with_target']) == len(rig.targets)


def test_a_detector_file_of_the_wrong_kind_is_refused(ros, tmp_path):
    with pytest.raises(ValueError, match="configures a 'color' target but kind = 'aruco'"):
        TargetNode(context=ros.context, parameter_overrides=[
            Parameter('kind', value='aruco'),
            Parameter('detector_config', value=RED_CAN_YAML)])
    bad = tmp_path / 'bad.yaml'
    bad.write_text('kind: color\nhue_range: [170, 300]\n')
    with pytest.raises(ValueError, match='hue_range'):
        TargetNode(context=ros.context, parameter_overrides=[
            Parameter('detector_config', value=str(bad))])
    with pytest.raises(ValueError, match='no such file'):
        TargetNode(context=ros.context, parameter_overrides=[
            Parameter('detector_config', value=str(tmp_path / 'missing.yaml'))])
