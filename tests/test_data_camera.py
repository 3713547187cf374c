"""Frames resampled from one camera to another (`dvo.data.camera`): the affine map of the intrinsics, the warp."""

import numpy as np
import pytest

from dvo.data.camera import Camera, Framing, affine_between, pinhole, scale_intrinsics, to_camera

KITTI_06 = pinhole(707.0912, 707.0912, 601.8873, 183.1104)  # calib P0, at 1226x370
NETWORK = Camera(pinhole(110.784, 110.784, 95.5, 31.5), (64, 192))  # the demo's: 0.577 W, the image centre


def _project(K: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, 3) camera-frame points -> (N, 2) pixels of camera K."""
    uvw = points @ K.T
    return uvw[:, :2] / uvw[:, 2:]


def test_a_point_projected_by_the_source_lands_where_the_target_projects_it() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform([-5, -2, 2], [5, 2, 40], size=(50, 3))
    affine = affine_between(KITTI_06, NETWORK.K)
    source = _project(KITTI_06, points)
    mapped = np.c_[source, np.ones(len(source))] @ affine.T
    np.testing.assert_allclose(mapped, _project(NETWORK.K, points), atol=1e-9)
    fx = NETWORK.K[0, 0] / KITTI_06[0, 0]  # u' = fx_d / fx_s (u - cx_s) + cx_d
    np.testing.assert_allclose(affine, [[fx, 0, NETWORK.K[0, 2] - fx * KITTI_06[0, 2]],
                                        [0, fx, NETWORK.K[1, 2] - fx * KITTI_06[1, 2]]])


def test_scaled_intrinsics_keep_the_pixel_centres() -> None:
    """A resize by s maps u to (u + 0.5) s - 0.5; so does the scaled camera."""
    K = scale_intrinsics(KITTI_06, (370, 1226), (185, 613))
    np.testing.assert_allclose(affine_between(KITTI_06, K), [[0.5, 0, -0.25], [0, 0.5, -0.25]])
    assert Camera(KITTI_06, (370, 1226)).at((185, 613)).K.tolist() == K.tolist()


@pytest.mark.parametrize("source", [(370, 1226), (64, 192), (48, 120)], ids=["down", "same", "up"])
def test_a_bright_spot_moves_where_the_cameras_say(source: tuple[int, int]) -> None:
    """A blurred spot at a known source pixel lands at its mapped pixel (down- and upscaling, and identity)."""
    H, W = source
    K = pinhole(0.577 * W * 1.1, 0.577 * W * 1.1, W / 2 + 3.0, H / 2 - 2.0)
    u, v = 0.6 * W, 0.4 * H
    yy, xx = np.mgrid[:H, :W]
    sigma = 0.02 * W
    spot = np.exp(-((xx - u) ** 2 + (yy - v) ** 2) / (2 * sigma**2))
    image = np.repeat((255 * spot).astype(np.uint8)[:, :, None], 3, axis=2)
    out = to_camera(image, K, NETWORK).astype(np.float64)[:, :, 0]
    assert out.shape == NETWORK.size
    expected = affine_between(K, NETWORK.K) @ [u, v, 1.0]
    weights = out / out.sum()
    centroid = [(weights * np.mgrid[:64, :192][1]).sum(), (weights * np.mgrid[:64, :192][0]).sum()]
    np.testing.assert_allclose(centroid, expected, atol=0.15)


def test_a_frame_of_the_target_camera_is_left_as_it_is() -> None:
    image = np.random.default_rng(1).integers(0, 256, (64, 192, 3), dtype=np.uint8)
    assert to_camera(image, NETWORK.K, NETWORK) is image


def test_framing_resizes_without_a_camera_and_warps_with_one() -> None:
    source = Camera(KITTI_06, (370, 1226))
    resized = Framing.of(source, (64, 192))
    assert not resized.warp and resized.target.K.tolist() == scale_intrinsics(KITTI_06, (370, 1226), (64, 192)).tolist()
    warped = Framing.of(source, camera=NETWORK)
    assert warped.warp and warped.target is NETWORK
    assert warped(np.zeros((370, 1226, 3), np.uint8)).shape == (64, 192, 3)


def test_a_camera_round_trips_through_plain_lists() -> None:
    data = NETWORK.to_dict()
    assert isinstance(data["K"], list) and data["size"] == [64, 192]
    back = Camera.from_dict(data)
    assert back.size == NETWORK.size and np.array_equal(back.K, NETWORK.K)
    with pytest.raises(ValueError, match="K \\(3, 3\\)"):
        Camera.from_dict({"K": [[1.0, 0.0]], "size": [1, 2]})
