"""Precise BatchNorm statistics: the plain average over the batches given, nothing else changed."""

import pytest
import torch
from torch import nn

from dvo.errors import ConfigError
from dvo.model import AdaptiveMemoryVO
from dvo.model.batchnorm import batchnorm_layers, recalibrate_batchnorm


def test_statistics_become_the_average_over_every_batch() -> None:
    torch.manual_seed(0)
    model = nn.Sequential(nn.Conv2d(3, 4, 3), nn.BatchNorm2d(4), nn.ReLU(), nn.Conv2d(4, 2, 1), nn.BatchNorm2d(2))
    model.eval()
    weights = {k: v.clone() for k, v in model.state_dict().items() if "running" not in k and "tracked" not in k}
    batches = [torch.randn(5, 3, 8, 8) * (1 + i) + i for i in range(6)]  # statistics that change batch to batch
    assert recalibrate_batchnorm(model, model, batches) == 6
    conv, bn = model[0], model[1]
    features = [conv(x) for x in batches]
    mean = torch.stack([f.mean(dim=(0, 2, 3)) for f in features]).mean(0)
    var = torch.stack([f.var(dim=(0, 2, 3), unbiased=True) for f in features]).mean(0)
    torch.testing.assert_close(bn.running_mean, mean, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(bn.running_var, var, rtol=1e-4, atol=1e-5)
    assert not model.training and bn.momentum == 0.1  # mode and momentum as before
    for key, value in weights.items():
        torch.testing.assert_close(model.state_dict()[key], value)


def test_the_network_has_layers_to_recalibrate_and_a_failure_keeps_the_old_statistics() -> None:
    assert len(batchnorm_layers(AdaptiveMemoryVO(width=1 / 16, batch_norm=True, head_norm="batch"))) > 0
    with pytest.raises(ConfigError, match="no BatchNorm"):
        recalibrate_batchnorm(nn.Linear(2, 2), lambda b: None, [torch.zeros(1, 2)])
    model = nn.Sequential(nn.Linear(3, 3), nn.BatchNorm1d(3))
    before = model[1].running_mean.clone()
    with pytest.raises(ConfigError, match="no batches"):
        recalibrate_batchnorm(model, model, [])
    torch.testing.assert_close(model[1].running_mean, before)

    def fails(batch: torch.Tensor) -> None:
        model(batch)
        raise RuntimeError("bad batch")

    with pytest.raises(RuntimeError, match="bad batch"):
        recalibrate_batchnorm(model, fails, [torch.randn(4, 3) + 5])
    torch.testing.assert_close(model[1].running_mean, before)
    assert model[1].momentum == 0.1
