"""The road scenes (`--motion road`): the road drawn on the ground, its cross-section, the roadside materials."""

import numpy as np
import pytest
import torch

from dvo.render import make_sequence
from dvo.render.camera import render
from dvo.render.materials import ASPHALT, GRASS, Material, Road, band, road_position
from dvo.render.scenes import CAMERA_HEIGHT


def test_band_is_the_share_of_the_footprint_inside_the_interval() -> None:
    x = torch.tensor([0.0, 1.0, 2.0, 5.0])
    share = band(x, 1.0, 3.0, torch.full_like(x, 1.0))
    assert share.tolist() == pytest.approx([0.0, 0.5, 1.0, 0.0])
    assert band(torch.tensor([0.0]), -1.0, 1.0, torch.tensor([0.5])).item() == pytest.approx(1.0)


def test_road_position_measures_distance_and_arc_along_a_bent_centre_line() -> None:
    points = torch.tensor([[0.0, 0.0], [0.0, 10.0], [10.0, 10.0]])
    road = Road(points, torch.tensor([0.0, 10.0, 20.0]), 3.0, 2.0, True)
    distance, arc = road_position(torch.tensor([[1.0, 5.0], [5.0, 8.0], [500.0, 500.0]]), road)
    assert distance[:2].tolist() == pytest.approx([1.0, 2.0])
    assert arc[:2].tolist() == pytest.approx([5.0, 15.0])
    assert distance[2] > road.half_width + road.pavement  # far from every segment: the verge


@pytest.fixture(scope="module")
def street():
    return make_sequence(60, (64, 192), "road", seed=3)


def test_the_camera_sees_asphalt_below_it_and_the_roadside_materials(street) -> None:
    scene = street.scene
    assert scene.road is not None and scene.materials is not None
    kinds = set(scene.materials.tolist())
    assert {Material.GROUND, Material.FACADE, Material.FOLIAGE} <= kinds
    frame = render(scene, torch.from_numpy(street.poses[10]), torch.from_numpy(street.intrinsics), street.size)
    below = frame.image[-3:, 90:102].reshape(-1, 3).mean(0)  # the road just ahead, bottom centre
    asphalt, grass = torch.tensor(ASPHALT), torch.tensor(GRASS)
    assert (below - asphalt).abs().max() < 0.15 and (below - grass).abs().max() > 0.1
    ground = frame.box == 0
    assert ground[-1].all() and torch.isfinite(frame.depth[ground]).all()
    # Every box stands clear of the camera's path, the ground lies CAMERA_HEIGHT below it.
    path = street.poses[:, :3, 3]
    assert scene.centers[0, 1] - scene.half_sizes[0, 1] == pytest.approx(CAMERA_HEIGHT)
    for center, half in zip(scene.centers[1:].numpy(), scene.half_sizes[1:].numpy(), strict=True):
        gap = np.linalg.norm((path - center)[:, [0, 2]], axis=-1).min()
        assert gap > np.hypot(half[0], half[2])


def test_road_scenes_are_deterministic_and_vary_with_the_seed(street) -> None:
    again = make_sequence(60, (64, 192), "road", seed=3)
    other = make_sequence(60, (64, 192), "road", seed=4)
    assert torch.equal(again.scene.centers, street.scene.centers)
    assert street.scene.road.half_width != other.scene.road.half_width
    first = next(iter(street.frames()))
    assert np.array_equal(first, next(iter(again.frames())))
