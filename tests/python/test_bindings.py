"""The graspability Python module: hands, arrays in and out, the same grasps as
the CLI on the same input and options, errors as Python exceptions."""

import json
import threading
import time

import numpy as np
import pytest

import graspability as gr
from conftest import (BOX_PCD, PHOXI_DEPTH, PHOXI_INTR, PHOXI_MASK, REPO, need,
                      run_cli_json)


# --------------------------------------------------------------------------- helpers

def assert_same_as_cli(result, doc, hand_fingers=2):
    """Python arrays and Grasp objects equal to the CLI's JSON, number for number."""
    grasps = doc["grasps"]
    assert len(result) == len(grasps) == doc["grasp_count"]
    k = len(grasps)
    assert result.positions.shape == (k, 3)
    assert result.rotations.shape == (k, 3, 3)
    assert result.widths.shape == (k,)
    assert result.scores.shape == (k,)
    assert result.fingertips.shape == (k, hand_fingers, 3)
    if k == 0:
        return
    # JSON numbers are written round-trip exact: the values must be equal, not close.
    np.testing.assert_array_equal(result.positions, [g["position_m"] for g in grasps])
    np.testing.assert_array_equal(result.rotations,
                                  [np.reshape(g["rotation"], (3, 3)) for g in grasps])
    np.testing.assert_array_equal(result.widths, [g["opening_width_m"] for g in grasps])
    np.testing.assert_array_equal(result.scores, [g["score"] for g in grasps])
    np.testing.assert_array_equal(result.fingertips, [g["fingertips_m"] for g in grasps])
    np.testing.assert_array_equal(result.tcp_positions, [g["tcp_position_m"] for g in grasps])
    np.testing.assert_array_equal(result.pregrasp_positions,
                                  [g["pregrasp_position_m"] for g in grasps])
    for g, j in zip(result, grasps):
        assert g.rank == j["rank"]
        assert g.level_m == j["level_m"]
        assert g.angle_rad == j["angle_rad"]
        np.testing.assert_array_equal(g.pixel, j["pixel"])
        np.testing.assert_array_equal(g.quaternion_xyzw, j["quaternion_xyzw"])
        np.testing.assert_array_equal(g.approach, j["approach"])


def box_points():
    return gr.load_pcd(str(need(BOX_PCD)))


# --------------------------------------------------------------------------- hands

def test_module_has_a_version():
    assert gr.__version__.count(".") == 2


def test_hand_from_file_and_parallel_agree():
    from_file = gr.Hand.from_file(str(REPO / "hands" / "parallel.yaml"))
    built = gr.Hand.parallel(finger_width_mm=10, finger_breadth_mm=20, opening_min_mm=20,
                             opening_max_mm=60, insertion_depth_mm=30)
    assert from_file == built
    assert gr.Hand.parallel() == built  # defaults: hands/parallel.yaml
    assert built.type == "parallel"
    assert built.finger_count == 2
    assert built.opening_min_m == pytest.approx(0.020)
    assert built.opening_max_m == pytest.approx(0.060)
    assert built.insertion_depth_m == pytest.approx(0.030)
    assert repr(built) == ("Hand(parallel, 2 fingers 10 x 20 mm, opening 20-60 mm, "
                           "insertion 30 mm)")
    assert gr.Hand.from_yaml(built.to_yaml()) == built


def test_hand_parallel_min_grip_depth_and_three_finger():
    h = gr.Hand.parallel(insertion_depth_mm=40, min_grip_depth_mm=15)
    assert h.min_grip_depth_m == pytest.approx(0.015)
    t = gr.Hand.three_finger(finger_width_mm=10, finger_breadth_mm=15, opening_min_mm=20,
                             opening_max_mm=60, insertion_depth_mm=30)
    assert t == gr.Hand.from_file(str(REPO / "hands" / "three_finger.yaml"))
    assert t.type == "three_finger"
    assert t.finger_count == 3


def test_hand_errors_name_the_file_or_key(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        gr.Hand.from_file(str(missing))
    bad = tmp_path / "bad.yaml"
    bad.write_text("type: parallel\nfinger_width_mm: 10\n")
    with pytest.raises(RuntimeError, match="bad.yaml"):
        gr.Hand.from_file(str(bad))
    with pytest.raises(ValueError, match="opening_min_mm"):
        gr.Hand.parallel(opening_min_mm=80, opening_max_mm=60)
    with pytest.raises(ValueError, match="finger_width_mm"):
        gr.Hand.parallel(finger_width_mm=-1)


# --------------------------------------------------------------------------- inputs

def test_load_pcd_keeps_the_organized_shape():
    points = box_points()
    assert points.shape == (240, 320, 3)
    assert points.dtype == np.float32
    assert np.isfinite(points).all(axis=2).sum() > 1000


def test_load_depth_is_metres_with_nan_for_no_data():
    depth = gr.load_depth(str(need(PHOXI_DEPTH)))
    raw = np.load(str(PHOXI_DEPTH))[:, :, 0]
    assert depth.shape == raw.shape == (386, 516)
    np.testing.assert_array_equal(np.isnan(depth), raw <= 0)
    np.testing.assert_array_equal(depth[raw > 0], raw[raw > 0])


# --------------------------------------------------------------------------- same as the CLI

def test_detect_on_a_pcd_equals_the_cli():
    doc, text = run_cli_json("clouds/box.pcd", "--top", 5)
    result = gr.detect(box_points(), top=5)
    assert len(result) > 0
    assert_same_as_cli(result, doc)
    # The whole document too (same hand, container and frame blocks).
    assert result.to_json("clouds/box.pcd") == text


def test_detect_with_options_equals_the_cli(tmp_path):
    pose = np.array([[0, -1, 0, 0.4], [-1, 0, 0, 0.1], [0, 0, -1, 1.2], [0, 0, 0, 1]], float)
    pose_file = tmp_path / "camera.pose.txt"
    pose_file.write_text("\n".join(" ".join(repr(v) for v in row) for row in pose) + "\n")
    doc, _ = run_cli_json("clouds/box.pcd", "--hand", "hands/parallel_wide.yaml", "--top", 4,
                          "--no-refine", "--width-step-mm", 5, "--angle-step-deg", 15,
                          "--resolution-mm", 3, "--unknown", "obstacle", "--nms-distance-mm", 25,
                          "--camera-pose", pose_file, "--tcp-offset-mm", 120, "--pregrasp-mm", 50,
                          "--threads", 2)
    result = gr.detect(box_points(), str(REPO / "hands" / "parallel_wide.yaml"), top=4,
                       refine=False, width_step_mm=5, angle_step_deg=15, resolution_mm=3,
                       unknown="obstacle", nms_distance_mm=25, camera_pose=pose,
                       tcp_offset_mm=120, pregrasp_mm=50, threads=2)
    assert len(result) > 0
    assert_same_as_cli(result, doc)
    assert result.frame == "robot base (camera_pose, camera to base, applied); lengths in metres"
    # The pose as a file: the same grasps and the CLI's frame description.
    from_file = gr.detect(box_points(), str(REPO / "hands" / "parallel_wide.yaml"), top=4,
                          refine=False, width_step_mm=5, angle_step_deg=15, resolution_mm=3,
                          unknown="obstacle", nms_distance_mm=25, camera_pose=str(pose_file),
                          tcp_offset_mm=120, pregrasp_mm=50, threads=2)
    np.testing.assert_array_equal(from_file.positions, result.positions)
    assert from_file.frame == doc["frame"]


def test_detect_depth_on_a_phoxi_npy_equals_the_cli():
    doc, text = run_cli_json(need(PHOXI_DEPTH).relative_to(REPO), "--intrinsics",
                             need(PHOXI_INTR).relative_to(REPO), "--top", 5)
    depth = np.load(str(PHOXI_DEPTH))  # (386, 516, 1) float32 metres, 0 = no data
    result = gr.detect_depth(depth, str(PHOXI_INTR), top=5)
    assert len(result) == 5
    assert_same_as_cli(result, doc)
    assert result.to_json(doc["input"]) == text


def test_detect_depth_with_mask_and_approach_auto_equals_the_cli():
    doc, _ = run_cli_json(need(PHOXI_DEPTH).relative_to(REPO), "--intrinsics",
                          need(PHOXI_INTR).relative_to(REPO), "--mask",
                          need(PHOXI_MASK).relative_to(REPO), "--approach", "auto", "--top", 3,
                          "--resolution-mm", 4, "--angle-step-deg", 15)
    depth = np.load(str(PHOXI_DEPTH))
    # The same intrinsics as a matrix K, the same mask as a file name.
    k = np.array([[552.5, 0, 255.5], [0, 552.5, 191.75], [0, 0, 1]])
    result = gr.detect_depth(depth, k, mask=str(PHOXI_MASK), approach="auto", top=3,
                             resolution_mm=4, angle_step_deg=15)
    assert_same_as_cli(result, doc)


def test_integer_depth_with_a_scale_equals_float_metres():
    depth = np.load(str(need(PHOXI_DEPTH)))[100:300, 100:400, 0]  # a crop: a quicker search
    k = (552.5, 552.5, 155.5, 91.75)
    mm = np.round(depth * 1000).astype(np.uint16)
    # A crop's border is no view edge: parts cut by it are parts (workspace none).
    fast = {"top": 3, "resolution_mm": 4, "workspace": "none"}
    as_int = gr.detect_depth(mm, k, **fast)  # uint16: depth_scale 0.001 by default
    as_float = gr.detect_depth(mm.astype(np.float32) / np.float32(1000), k, **fast)
    assert len(as_int) == 3
    np.testing.assert_allclose(as_int.positions, as_float.positions, atol=1e-6)
    as_scaled = gr.detect_depth(mm, k, depth_scale=0.001, **fast)
    np.testing.assert_array_equal(as_scaled.positions, as_int.positions)


# --------------------------------------------------------------------------- results

def test_results_are_arrays_and_grasp_objects():
    result = gr.detect(box_points(), top=3)
    k = len(result)
    assert k > 0
    assert result.scores.dtype == np.float64
    assert np.all(np.diff(result.scores) <= 0)  # best first
    g = result[0]
    assert g.rank == 1
    assert g.score == result.scores[0]
    np.testing.assert_array_equal(g.position_m, result.positions[0])
    np.testing.assert_array_equal(g.rotation, result.rotations[0])
    assert g.opening_width_m == result.widths[0]
    np.testing.assert_allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(g.pose[:3, 3], g.position_m)
    # The fingertips are opening_width apart along the closing axis.
    tips = g.fingertips_m
    assert tips.shape == (2, 3)
    assert np.linalg.norm(tips[1] - tips[0]) == pytest.approx(g.opening_width_m, abs=1e-9)
    assert repr(g).startswith("Grasp(rank=1, score=")
    assert repr(result).startswith(f"Detection({k} grasp")
    assert [x.rank for x in result] == list(range(1, k + 1))
    assert result[-1].rank == k
    with pytest.raises(IndexError):
        result[k]
    assert result.diagnosis == ""
    assert set(result.stage_times) >= {"height_map", "evaluate"}


def test_unorganized_points_give_grasps_too():
    points = box_points().reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)].astype(np.float64)
    result = gr.detect(points, top=2)
    assert len(result) > 0


def test_no_grasp_comes_with_a_diagnosis():
    # A flat floor and nothing on it: nothing to grasp.
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 101), np.linspace(-0.1, 0.1, 101))
    floor = np.stack([x, y, np.full_like(x, 0.8)], axis=2)
    result = gr.detect(floor)
    assert len(result) == 0
    assert result.positions.shape == (0, 3)
    assert result.fingertips.shape == (0, 2, 3)
    assert result.diagnosis != ""
    assert json.loads(result.to_json())["grasp_count"] == 0


def test_the_search_releases_the_gil():
    points = box_points()
    done = threading.Event()
    ticks = []

    def search():
        gr.detect(points, top=10)
        done.set()

    worker = threading.Thread(target=search)
    worker.start()
    while not done.is_set():
        ticks.append(time.monotonic())
        time.sleep(0.001)
    worker.join()
    # This thread kept running during the search (a held GIL would stop it).
    assert len(ticks) > 20


# --------------------------------------------------------------------------- errors

def test_bad_paths_raise_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.pcd"):
        gr.load_pcd(str(tmp_path / "missing.pcd"))
    with pytest.raises(FileNotFoundError, match="missing.intr"):
        gr.detect_depth(np.ones((4, 4), np.float32), str(tmp_path / "missing.intr"))
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        gr.detect(box_points(), str(tmp_path / "missing.yaml"))


def test_a_corrupt_pcd_raises_with_the_file_name(tmp_path):
    bad = tmp_path / "bad.pcd"
    bad.write_text("VERSION 0.7\nFIELDS x y z\n")
    with pytest.raises(RuntimeError, match="bad.pcd"):
        gr.load_pcd(str(bad))


@pytest.mark.parametrize("shape", [(10,), (10, 2), (4, 5, 4), (2, 3, 4, 3)])
def test_bad_point_shapes_raise_value_error(shape):
    with pytest.raises(ValueError, match=r"\(N, 3\) or an organized \(H, W, 3\)"):
        gr.detect(np.zeros(shape, np.float32))


def test_bad_depth_arrays_raise():
    k = (500.0, 500.0, 2.0, 2.0)
    with pytest.raises(ValueError, match=r"\(H, W\) or \(H, W, 1\)"):
        gr.detect_depth(np.ones((4, 4, 3), np.float32), k)
    with pytest.raises(TypeError, match="8-bit"):
        gr.detect_depth(np.ones((4, 4), np.uint8), k)
    with pytest.raises(ValueError, match="no valid depth pixel"):
        gr.detect_depth(np.zeros((4, 4), np.float32), k)
    with pytest.raises(ValueError, match="fx"):
        gr.detect_depth(np.ones((4, 4), np.float32), (0.0, 500.0, 2.0, 2.0))
    with pytest.raises(ValueError, match="K must be"):
        gr.detect_depth(np.ones((4, 4), np.float32), (1.0, 2.0))
    with pytest.raises(ValueError, match="depth_scale"):
        gr.detect_depth(np.ones((4, 4), np.uint16), k, depth_scale=5.0)


@pytest.mark.parametrize("options, error, pattern", [
    ({"top": 0}, ValueError, r"top=0 is outside \[1, 100000\]"),
    ({"top": 2.5}, ValueError, "top=2.5 is not an integer"),
    ({"top": "5"}, TypeError, "top= must be a number"),
    ({"resolution_mm": 100}, ValueError, r"resolution_mm=100 is outside \[0.2, 50\] mm"),
    ({"method": "fast"}, ValueError, "method='fast' is not one of 'exact'"),
    ({"unknown": "maybe"}, ValueError, "unknown='maybe'"),
    ({"approach": (0, 0, 0)}, ValueError, "zero vector"),
    ({"approach": "sideways"}, ValueError, "approach='sideways'"),
    ({"refine": 1}, TypeError, "refine= must be True or False"),
    ({"roi": (0, 0, 0, -1, 1, 1)}, ValueError, "x0 = 0 must be smaller than x1 = -1"),
    ({"camera_pose": np.eye(3)}, ValueError, "camera_pose= must be a 4x4"),
    ({"camera_pose": np.diag([2.0, 1, 1, 1])}, ValueError, "camera_pose=: "),
    ({"eigen_count": 5}, ValueError, "eigen_count= applies to the eigen methods only"),
    ({"topp": 5}, TypeError, r"unknown option topp= \(options: top, method"),
])
def test_bad_option_values_raise(options, error, pattern):
    with pytest.raises(error, match=pattern):
        gr.detect(box_points(), **options)


def test_failed_detection_raises_the_library_message():
    with pytest.raises(RuntimeError, match="detection failed: The input cloud is empty"):
        gr.detect(np.zeros((0, 3)))
    # A cloud in millimetres: the library refuses the scale and says why.
    with pytest.raises(RuntimeError, match="detection failed: .*millimetres"):
        gr.detect(box_points() * 1000)
    with pytest.raises(ValueError, match="roi="):
        gr.detect(box_points(), roi=(10, 10, 10, 11, 11, 11))


def test_detect_with_background_roi_and_an_eigen_method_equals_the_cli():
    roi = (-0.2, -0.2, 0.3, 0.2, 0.2, 1.5)
    doc, _ = run_cli_json("clouds/bin_01.pcd", "--background", "clouds/bin_empty.pcd", "--top", 3,
                          "--method", "eigen-grid", "--contribution-ratio", 0.5, "--roi",
                          ",".join(map(str, roi)), "--sensor-origin", "0,0,0.01", "--container",
                          "none", "--fill-holes", 1)
    result = gr.detect(gr.load_pcd(str(REPO / "clouds" / "bin_01.pcd")), top=3,
                       background=gr.load_pcd(str(REPO / "clouds" / "bin_empty.pcd")),
                       method="eigen-grid", contribution_ratio=0.5, roi=roi,
                       sensor_origin=(0, 0, 0.01), container="none", fill_holes=1)
    assert len(result) == 3
    assert_same_as_cli(result, doc)


def test_inline_intrinsics_text_and_its_errors():
    depth = np.load(str(need(PHOXI_DEPTH)))[100:300, 100:400, 0]
    fast = {"top": 2, "resolution_mm": 4}
    a = gr.detect_depth(depth, "552.5,552.5,155.5,91.75", **fast)
    b = gr.detect_depth(depth, (552.5, 552.5, 155.5, 91.75), **fast)
    np.testing.assert_array_equal(a.positions, b.positions)
    with pytest.raises(ValueError, match="K: "):
        gr.detect_depth(depth, "552.5,552.5")
    with pytest.raises(TypeError, match="top= must be a number"):
        gr.detect(box_points(), top=np.arange(3))


def test_ctrl_c_abandons_a_long_search():
    import _thread
    points = box_points()
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # A fine grid without refinement: far longer than the 0.5 s before the interrupt.
        gr.detect(points, refine=False, width_step_mm=0.5, angle_step_deg=0.5, threads=1)
    timer.join()
    assert time.monotonic() - start < 10
