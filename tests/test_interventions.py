"""Test-time interventions on Refining: each switches off what it names, and only inside."""

import pytest
import torch

from dvo.errors import ConfigError
from dvo.geometry import integrate
from dvo.model import AdaptiveMemoryVO
from dvo.model.interventions import Intervention, applicable, intervene
from dvo.model.refining import uniform_attention

TINY = 1 / 16


@pytest.fixture(scope="module")
def network() -> AdaptiveMemoryVO:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(width=TINY, refining_output="residual", memory_size=4, theta_trans=0.0,
                             attention_temperature=0.05).eval()
    for p in model.refining.se3.parameters():  # a correction far from the identity, as after training
        p.data.normal_(0, 0.5)
    return model


@torch.no_grad()
def test_each_intervention_changes_what_it_names_and_only_inside(network: AdaptiveMemoryVO) -> None:
    images = torch.rand(2, 6, 3, 64, 64)
    reference = network(images)
    with intervene(network, Intervention.UNIFORM):
        uniform = network(images)
    torch.testing.assert_close(uniform.alpha[:, 0], uniform_attention(reference.slot_frame >= 0))
    with intervene(network, "zeroed"):
        zeroed = network(images)
    with intervene(network, "no_correction"):
        composed = network(images)
    torch.testing.assert_close(composed.abs_poses, integrate(reference.rel_poses))
    for changed in (uniform, zeroed, composed):
        torch.testing.assert_close(changed.rel_poses, reference.rel_poses)  # Tracking untouched
        assert not torch.allclose(changed.abs_poses, reference.abs_poses)
    torch.testing.assert_close(network(images).abs_poses, reference.abs_poses)  # as before on leaving


def test_interventions_need_a_refining_they_apply_to() -> None:
    assert applicable(AdaptiveMemoryVO(mode="tracking", width=TINY)) == []
    assert applicable(AdaptiveMemoryVO(width=TINY)) == [Intervention.UNIFORM, Intervention.ZEROED]
    assert applicable(AdaptiveMemoryVO(width=TINY, refining_output="residual")) == list(Intervention)
    with pytest.raises(ConfigError, match="no Refining"), intervene(AdaptiveMemoryVO(mode="tracking", width=TINY),
                                                                     "uniform"):
        pass
    with pytest.raises(ConfigError, match="residual"), intervene(AdaptiveMemoryVO(width=TINY), "no_correction"):
        pass
