"""Arrays of dtypes that cannot hold numbers (strings, bytes, voids) as a mask,
a camera pose, points, a depth image, intrinsics or a numeric keyword: each
raises TypeError naming the argument; none crashes the interpreter (a
failed conversion was once read as an array)."""

import numpy as np
import pytest

import graspability as gr
from conftest import PHOXI_DEPTH, PHOXI_INTR, need

NON_NUMERIC = ["U1", "S1", "S2", "S8", "U3", "V4"]


@pytest.fixture(scope="module")
def depth():
    need(PHOXI_DEPTH)
    return np.load(PHOXI_DEPTH)


@pytest.mark.parametrize("dtype", NON_NUMERIC)
def test_a_mask_that_holds_no_numbers_is_refused(depth, dtype):
    mask = np.zeros(depth.shape[:2], dtype)
    with pytest.raises(TypeError, match="mask="):
        gr.detect_depth(depth, str(PHOXI_INTR), mask=mask)


@pytest.mark.parametrize("pose", [np.zeros((4, 4), "U1"), np.array([["a"] * 4] * 4),
                                  np.zeros((4, 4), "V4")])
def test_a_camera_pose_that_holds_no_numbers_is_refused(depth, pose):
    with pytest.raises(TypeError, match="camera_pose="):
        gr.detect_depth(depth, str(PHOXI_INTR), camera_pose=pose)


@pytest.mark.parametrize("dtype", NON_NUMERIC)
def test_points_and_depth_that_hold_no_numbers_are_refused(dtype):
    with pytest.raises(TypeError):
        gr.detect(np.zeros((100, 3), dtype))
    with pytest.raises(TypeError):
        gr.detect_depth(np.zeros((20, 30), dtype), str(PHOXI_INTR))


def test_intrinsics_and_keywords_that_hold_no_numbers_are_refused(depth):
    with pytest.raises(TypeError):
        gr.detect_depth(depth, np.array([["a", "b", "c"]] * 3))
    with pytest.raises(TypeError, match="sensor_origin="):
        gr.detect_depth(depth, str(PHOXI_INTR), sensor_origin=np.array(["a", "b", "c"]))
