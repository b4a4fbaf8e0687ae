"""What a new user of the module trips on (issue 31): shipped hands by name,
intrinsics as dicts and camera objects, short messages for bad lists, errors
said once in the module's terms, the grasps' image pixels and GraspNet arrays."""

import json
import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

import graspability as gr
from conftest import BOX_PCD, PHOXI_DEPTH, PHOXI_INTR, REPO, cli_path, need, run_cli_json

FAST = {"top": 2, "resolution_mm": 4}


def box_points():
    return gr.load_pcd(str(need(BOX_PCD)))


@pytest.fixture(scope="module")
def phoxi():
    """The PhoXi depth image and its intrinsics file's dict."""
    depth = np.load(str(need(PHOXI_DEPTH)))
    return depth, json.loads(need(PHOXI_INTR).read_text())


# --------------------------------------------------------------------------- hands by name

@pytest.mark.parametrize("name", ["parallel_wide", "parallel_wide.yaml"])
def test_a_shipped_hand_by_name_is_that_file(name):
    by_name = gr.detect(box_points(), name, **FAST)
    by_file = gr.detect(box_points(), str(REPO / "hands" / "parallel_wide.yaml"), **FAST)
    assert by_name.hand == by_file.hand
    assert by_name.hand.opening_max_m != gr.Hand.parallel().opening_max_m
    np.testing.assert_array_equal(by_name.positions, by_file.positions)


def test_hand_from_file_takes_a_shipped_name_too():
    assert gr.Hand.from_file("three_finger") == gr.Hand.from_file(
        str(REPO / "hands" / "three_finger.yaml"))
    with pytest.raises(FileNotFoundError, match="no shipped hand has that name"):
        gr.Hand.from_file("no_such_hand")


def test_an_unknown_hand_name_says_what_the_cli_says():
    with pytest.raises(FileNotFoundError) as error:
        gr.detect(box_points(), "no_such_hand")
    message = error.value.strerror  # str() adds "[Errno 2] " and the file name
    assert "no shipped hand has that name" in message
    assert "parallel_wide" in message and "three_finger" in message
    cli = subprocess.run([cli_path(), "detect", str(BOX_PCD), "--hand", "no_such_hand"],
                         cwd=REPO, capture_output=True, text=True)
    assert cli.returncode == 1
    assert cli.stderr.strip() == "graspability: error: " + message
    with pytest.raises(TypeError, match="hand= must be .*shipped hand's name.*; got int"):
        gr.detect(box_points(), 5)


# --------------------------------------------------------------------------- intrinsics

class Open3dLikeIntrinsic:
    """What detect_depth() reads of Open3D's PinholeCameraIntrinsic."""

    def __init__(self, k, width, height):
        self.intrinsic_matrix = np.asarray(k, float)
        self.width = width
        self.height = height


def test_intrinsics_as_dicts_and_camera_objects_equal_the_file(phoxi):
    depth, intr = phoxi
    fx, fy, cx, cy = intr["_fx"], intr["_fy"], intr["_cx"], intr["_cy"]
    reference = gr.detect_depth(depth, str(PHOXI_INTR), **FAST)
    assert len(reference) == 2
    k = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
    for given in (
            {"fx": fx, "fy": fy, "cx": cx, "cy": cy},
            {"fx": fx, "fy": fy, "cx": cx, "cy": cy, "width": 516, "height": 386},
            intr,  # the .intr JSON as a dict (gqcnn/autolab)
            SimpleNamespace(fx=fx, fy=fy, cx=cx, cy=cy, skew=0.0, width=516, height=386),
            Open3dLikeIntrinsic(k, 516, 386)):
        result = gr.detect_depth(depth, given, **FAST)
        np.testing.assert_array_equal(result.positions, reference.positions)


def test_intrinsics_errors_name_what_was_given_and_what_is_accepted(phoxi):
    depth, intr = phoxi
    with pytest.raises(ValueError, match=r"no 'cy'.*keys given: 'fx', 'fy', 'cx'"):
        gr.detect_depth(depth, {"fx": 500.0, "fy": 500.0, "cx": 250.0})
    with pytest.raises(TypeError, match=r"K\['fx'\] must be a number .*got str 'a'"):
        gr.detect_depth(depth, {"fx": "a", "fy": 500.0, "cx": 250.0, "cy": 190.0})
    with pytest.raises(TypeError, match=r"K.fx \(SimpleNamespace\) must be a number .*\(2,\)"):
        gr.detect_depth(depth, SimpleNamespace(fx=np.array([1.0, 2.0]), fy=1.0, cx=1.0, cy=1.0))
    with pytest.raises(ValueError, match="_skew.*only zero skew"):
        gr.detect_depth(depth, dict(intr, _skew=0.5))
    with pytest.raises(TypeError) as error:
        gr.detect_depth(depth, object())
    message = str(error.value)
    for accepted in ("3x3 matrix", "dict with fx, fy, cx, cy", ".intr", "intrinsic_matrix",
                     "file name"):
        assert accepted in message
    assert message.endswith("; got object")
    # The image size an intrinsics object carries is checked as a file's is.
    with pytest.raises(RuntimeError, match="640"):
        gr.detect_depth(depth, Open3dLikeIntrinsic([[500, 0, 319.5], [0, 500, 239.5], [0, 0, 1]],
                                                   640, 480))
    with pytest.raises(ValueError, match="fx = 0"):
        gr.detect_depth(depth, SimpleNamespace(fx=0.0, fy=500.0, cx=1.0, cy=1.0))


# --------------------------------------------------------------------------- bad lists

@pytest.mark.parametrize("call", [
    lambda bad: gr.detect(bad),
    lambda bad: gr.detect_depth(bad, (500.0, 500.0, 2.0, 2.0)),
    lambda bad: gr.detect(box_points(), background=bad),
])
def test_a_list_that_is_no_array_is_summarised_not_printed(call):
    ragged = [[0.1, 0.2, 0.3]] * 5000 + [[0.1]]
    with pytest.raises(TypeError) as error:
        call(ragged)
    message = str(error.value)
    assert "list of length 5001" in message
    assert len(message) < 400, message


def test_a_file_name_for_an_array_names_the_loader():
    with pytest.raises(TypeError, match=r"points must be an array, not a file name .*load_pcd"):
        gr.detect(str(BOX_PCD))
    with pytest.raises(TypeError, match=r"depth must be an array, not a file name .*load_depth"):
        gr.detect_depth(str(PHOXI_DEPTH), str(PHOXI_INTR))


def test_a_long_list_as_intrinsics_is_summarised():
    with pytest.raises(TypeError) as error:
        gr.detect_depth(np.ones((4, 4), np.float32), ["a"] * 5000)
    assert "list of length 5000" in str(error.value)
    assert len(str(error.value)) < 800


# --------------------------------------------------------------------------- errors said once

def test_a_failed_detection_is_said_once_in_python_terms(capfd):
    with pytest.raises(RuntimeError) as error:
        gr.detect(box_points() * 1000)
    message = str(error.value)
    assert message.startswith("detection failed: ") and "millimetres" in message
    assert "resolution_m is" not in message and "SearchParams" not in message
    assert "pcl::" not in message and "e.g. points * 0.001" in message, message
    assert "millimetres" not in capfd.readouterr().err  # not printed as well


def test_the_budget_error_names_the_keywords(capfd):
    with pytest.raises(RuntimeError) as error:
        gr.detect(box_points(), max_work=1)
    message = str(error.value)
    assert "max_work= / max_memory_mb=" in message, message
    assert "resolution_mm=" in message and "max_levels=" in message
    for cli_or_cpp in ("--", "setMaxWork", "(CLI:", "resolution_m is"):
        assert cli_or_cpp not in message, message
    assert message.count("work budget") == 1
    assert "work budget" not in capfd.readouterr().err


def test_the_diagnosis_names_the_keywords():
    # A strip of 5 rows: nothing fills the gap (its border is no view edge).
    result = gr.detect(box_points()[:5], top=1, workspace="none")
    assert len(result) == 0
    assert "(min_contact_mm2=)" in result.diagnosis, result.diagnosis
    assert "min_contact_area_m2" not in result.diagnosis


# --------------------------------------------------------------------------- image pixels

def test_grasps_carry_the_image_pixel_of_the_json():
    doc, _ = run_cli_json("clouds/box.pcd", "--top", 3)
    result = gr.detect(box_points(), top=3)
    assert len(result) == 3
    for g, j in zip(result, doc["grasps"]):
        assert g.image_pixel == tuple(j["image_pixel"])
    np.testing.assert_array_equal(result.image_pixels, [j["image_pixel"] for j in doc["grasps"]])
    unorganized = box_points().reshape(-1, 3)
    unorganized = unorganized[np.isfinite(unorganized).all(axis=1)]
    flat = gr.detect(unorganized, top=1)
    assert flat[0].image_pixel is None
    assert np.isnan(flat.image_pixels).all() and flat.image_pixels.shape == (1, 2)


# --------------------------------------------------------------------------- GraspNet

def test_to_graspnet_is_the_graspgroup_layout():
    result = gr.detect(box_points(), top=3, camera_pose=np.diag([1.0, -1.0, -1.0, 1.0]))
    k = len(result)
    a = result.to_graspnet()
    assert a.shape == (k, 17) and a.dtype == np.float32
    np.testing.assert_allclose(a[:, 0], result.scores, rtol=1e-6)
    np.testing.assert_allclose(a[:, 1], result.widths, rtol=1e-6)
    np.testing.assert_allclose(a[:, 2], result.hand.finger_breadth_m, rtol=1e-6)
    depths = [g.insertion_depth_m for g in result]
    np.testing.assert_allclose(a[:, 3], depths, rtol=1e-6)
    rotations = a[:, 4:13].reshape(-1, 3, 3)  # GraspGroup.rotation_matrices()
    translations = a[:, 13:16]  # GraspGroup.translations()
    assert (a[:, 16] == -1).all()
    assert (result.to_graspnet(object_id=7)[:, 16] == 7).all()
    poses = result.to_graspnet_poses()
    assert poses.shape == (k, 4, 4)
    np.testing.assert_allclose(poses[:, :3, :3], rotations, atol=1e-6)
    np.testing.assert_allclose(poses[:, :3, 3], translations, atol=1e-6)
    for g, r, t, pose in zip(result, rotations, translations, poses):
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-5)
        # GraspNet's gripper: x approach, y closing, fingers reaching depth along x.
        np.testing.assert_allclose(r[:, 0], g.approach, atol=1e-6)
        np.testing.assert_allclose(r[:, 1], g.closing, atol=1e-6)
        np.testing.assert_allclose(t, g.position_m - g.insertion_depth_m * g.approach, atol=1e-6)
        tips = [pose @ [g.insertion_depth_m, s * g.opening_width_m / 2, 0, 1] for s in (1, -1)]
        np.testing.assert_allclose(sorted(map(tuple, np.array(tips)[:, :3])),
                                   sorted(map(tuple, g.fingertips_m)), atol=1e-6)
        np.testing.assert_allclose(g.to_graspnet(), a[g.rank - 1])
        np.testing.assert_allclose(g.to_graspnet_pose(), pose)
    np.testing.assert_allclose(result.poses, [g.pose for g in result])


def test_to_graspnet_needs_a_parallel_hand():
    three = gr.Hand.from_file(str(REPO / "hands" / "three_finger.yaml"))
    result = gr.detect(box_points(), three, top=1)
    assert len(result) == 1
    with pytest.raises(ValueError, match="parallel hand"):
        result.to_graspnet()
    with pytest.raises(ValueError, match="parallel hand"):
        result[0].to_graspnet_pose()
