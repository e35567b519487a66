"""Vision in the loop: rendered frames through the detector, in the node and the simulator."""

import os
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PointStamped, PoseArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo, Image

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.camera.model import CameraModel
from formation_follower.core.camera.mount import CameraMount
from formation_follower.core.geometry import quat_from_euler
from formation_follower.nodes.camera_simulator_node import camera_info_msg
from formation_follower.nodes.common import DEFAULT_QOS, SENSOR_QOS
from formation_follower.nodes.detector_node import DetectorNode
from formation_follower.nodes.messages import encoder
from formation_follower.paths import config_dir
from formation_follower.runners.rendered import RenderedLockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.vision.pipeline import DetectorPipeline, RenderConfig, RenderedCamera

INTR = CameraIntrinsics.thesis_default()
CAM = CameraModel(INTR, CameraMount.thesis_text())


def _frame(target, pos=(0.0, 0.0, 7.0), yaw=0.0, seed=0):
    quat = quat_from_euler(0.0, 0.0, yaw)
    rc = RenderedCamera(CAM, RenderConfig(), np.random.default_rng(seed))
    return rc.frame(pos, quat, target), quat


def test_pipeline_finds_the_target_where_the_camera_model_projects_it():
    target = np.array([4.5, 0.6, 3.0])
    img, quat = _frame(target)
    pipe = DetectorPipeline(INTR.K, INTR.D, INTR.width, INTR.height, RenderConfig().pattern,
                            0.7)
    dets, t, left, right = pipe(img)
    assert quat == (0.0, 0.0, 0.0, 1.0)
    uv, _ = CAM.project(target, np.array([0.0, 0.0, 7.0]), np.eye(3))
    assert t is not None and len(dets) == 1 and left is None and right is None
    assert np.hypot(t.u - uv[0, 0], t.v - uv[0, 1]) < 0.5  # pixels, raw (distorted) image
    # the 3-D position from the ellipse: the distance to 2 %
    p_c, R_w_cv = CAM.camera_pose(np.array([0.0, 0.0, 7.0]), np.eye(3))
    truth = R_w_cv.T @ (target - p_c)
    assert np.linalg.norm(t.position - truth) < 0.02 * np.linalg.norm(truth)


def test_no_target_in_an_empty_frame():
    img, _ = _frame(np.array([-20.0, 0.0, 3.0]))  # behind the camera
    pipe = DetectorPipeline(INTR.K, INTR.D, INTR.width, INTR.height, RenderConfig().pattern,
                            0.7)
    dets, t, _, _ = pipe(img)
    assert dets == [] and t is None


#: Seconds a wait for discovery or a message may take at most (a bound, not a timing).
WAIT_S = 60.0


def _spin_until(ex, done, what: str) -> None:
    """Spin ``ex`` until ``done()`` holds, at most :data:`WAIT_S` seconds."""
    end = time.monotonic() + WAIT_S
    while not done():
        assert time.monotonic() < end, f"waited {WAIT_S:g} s for {what}"
        ex.spin_once(timeout_sec=0.05)


def test_detector_node_publishes_the_target_and_an_empty_result():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        # the probe stands in for the camera: trusted to publish (nodes/graph_watch.py)
        node = DetectorNode(context=ctx, namespace="/uav1", parameter_overrides=[
            Parameter("trustedPublishers", value=["/probe"])])
        probe = rclpy.create_node("probe", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.add_node(probe)
        got_t, got_m = [], []
        subs = [probe.create_subscription(PointStamped, "/uav1/target_detection",
                                          got_t.append, SENSOR_QOS),
                probe.create_subscription(PoseArray, "/uav1/whycon/markers", got_m.append,
                                          SENSOR_QOS)]
        info = probe.create_publisher(CameraInfo, "/uav1/camera_info", DEFAULT_QOS)
        encode_info = encoder(CameraInfo)  # camera_info_msg builds a rosbags message
        pub = probe.create_publisher(Image, "/uav1/image_raw", DEFAULT_QOS)

        def info_and_matches() -> bool:  # camera_info as a camera sends it: again and again
            info.publish(encode_info(camera_info_msg(INTR, "uav1/camera", 0.0)))
            return bool(node.pipeline is not None and pub.get_subscription_count()
                        and all(s.get_publisher_count() for s in subs))

        _spin_until(ex, info_and_matches, "the detector's camera_info and the matching of "
                    "its topics")
        for target in (np.array([4.5, 0.0, 3.0]), np.array([-20.0, 0.0, 3.0])):
            img, _ = _frame(target)
            msg = Image(height=img.shape[0], width=img.shape[1], encoding="mono8",
                        step=img.shape[1], data=img.tobytes())
            msg.header.frame_id = "uav1/camera"
            n = len(got_m)
            msg.header.stamp = node.get_clock().now().to_msg()  # a fresh image
            pub.publish(msg)
            _spin_until(ex, lambda n=n: len(got_m) > n,
                        f"the markers of the frame with the target at {target}")
        assert len(got_t) == 1, f"expected 1 target detection (first frame), got {len(got_t)}"
        assert abs(got_t[0].point.x - 640) < 200, f"target at u = {got_t[0].point.x}"
        got = [len(m.poses) for m in got_m[-2:]]
        assert got == [1, 0], f"expected 1 marker, then none; got {got}"
        ex.shutdown()
        node.destroy_node()
        probe.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("duration", [15.0])
def test_thesis_scenario_with_rendered_images_keeps_the_target(duration):
    # the camera at 10 Hz instead of the scenario's 30: a third of the frames to render
    # (the suite's slowest test: 160 s at 30 Hz on a busy machine, about 40 CPU s at 10
    # for 25 s); 15 s: the formation has closed in and flown 12 m after the target on
    # the straight leg (the same metrics as at 25 s to 0.3 %)
    sc = load_scenario(config_dir() / "scenarios" / "vision_render.yaml",
                       [f"duration={duration}", "camera.rate=10.0"])
    assert sc.camera.render and sc.formation.size == 3
    sim = RenderedLockstepSim(build_world(sc))
    log = sim.run()
    m = compute_metrics(log)
    assert sim.frames > 0
    # the formation moved with the target (not a formation that stayed at the start)
    # (the target's start at 2 m/s^2 costs it v / 2a = 0.2 s)
    assert log.target[-1, 0] >= 0.8 * (duration - 0.2) - 0.1
    assert np.nanmax(log.positions[:, :, 0]) > 10.0
    assert m["target_visible_any"] >= 0.95, m
    assert m["target_estimate_error_rms"] < 0.2, m
    assert m["min_separation"] >= 3.0, m
