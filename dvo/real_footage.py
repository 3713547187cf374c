"""The real-footage check: how far a network trained on rendered frames is from real motion.

The real samples of `../shared/data` (a straight stretch of KITTI 06, 51 frames of its grey left camera; the
first 60 frames of TUM fr1/rpy, hand-held, mostly rotation) go through a network, its untrained twin (same
architecture and target statistics, fresh weights: it predicts the training split's mean motion) and the
classic baseline (`dvo.baseline`, which takes each step's length from the truth), and each estimate is judged
by `dvo.core.motion.footage_figures`: per-frame speed against the truth (ratio of the means, spread), total
turn and rotation, per-frame rotation and yaw-rate correlation, RPE over 1 s. `dvo demo` prints the table and
writes it under `"real"` of runs/demo/demo.json; `make bench` (benchmarks/bench_real.py) holds the same for the
shipped weights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
from rich.table import Table

from dvo.baseline import run_baseline
from dvo.core.motion import footage_figures
from dvo.data.select import read
from dvo.data.sequence import Sequence
from dvo.errors import DataError
from dvo.inference import LoadedNetwork, instantiate, load_network, predict_reader, without_initial_weights
from dvo.jsonfile import without_nan

REAL_DATA = Path("../shared/data")  # the real samples, relative to the project's root
WEIGHTS = {"kitti": Path("weights/kitti-synthetic.ckpt"), "tum": Path("weights/tum-synthetic.ckpt")}  # shipped


@dataclass(frozen=True)
class RealSample:
    """One real sample of the data folder.

    Attributes:
        key: its name in demo.json's `"real"` and in the table.
        dataset: its layout (`kitti`, `tum`): which network reads it.
        root: the dataset root inside the data folder.
        sequence: the sequence's name under the root.
        camera: KITTI's camera folder (ignored by TUM).
    """

    key: str
    dataset: str
    root: str
    sequence: str
    camera: str = "image_0"

    def read(self, data: Path) -> Sequence:
        """The sample's sequence (frames, stamps, poses) from the data folder `data`."""
        root = data / self.root
        if not root.is_dir():
            raise DataError(f"{root}: the real sample {self.key} is missing (the real data folder is {data})")
        return read(self.dataset, root, self.sequence, self.camera)


REAL_SAMPLES = (RealSample("kitti-06", "kitti", "kitti/dataset", "06"),
                RealSample("tum-fr1-rpy", "tum", "tum", "rgbd_dataset_freiburg1_rpy"))
ESTIMATORS = ("trained", "untrained", "baseline")  # the rows of each sample


def untrained_twin(network: LoadedNetwork, seed: int = 0) -> LoadedNetwork:
    """The same network with fresh weights (seeded) and the trained one's target statistics, in eval mode: it
    predicts the training split's mean motion, what the trained network is measured against."""
    L.seed_everything(seed, verbose=False)
    twin = instantiate(without_initial_weights(network.config), "model", L.LightningModule)
    twin.network.stats.load_state_dict(network.module.network.stats.state_dict())
    twin.hparams.eval_seq_len = network.module.eval_seq_len
    device = next(network.module.parameters()).device
    return replace(network, module=twin.to(device).eval())


def network_figures(network: LoadedNetwork, sequence: Sequence) -> dict[str, float]:
    """`footage_figures` of the network's trajectory of `sequence`, its frames framed as it trained on them
    (`LoadedNetwork.reader`: resampled to its camera)."""
    prediction = predict_reader(network.module, network.reader(sequence))
    return _figures(prediction.trajectory.poses.numpy(), sequence)


def baseline_figures(sequence: Sequence) -> dict[str, float]:
    """`footage_figures` of the classic baseline's trajectory of `sequence` at its native size (the step
    lengths are the truth's: its speed ratio is 1 by construction)."""
    return _figures(run_baseline(sequence).poses, sequence)


def _figures(est: np.ndarray, sequence: Sequence) -> dict[str, float]:
    assert sequence.poses is not None  # `RealSample.read` reads samples with ground truth
    return footage_figures(est, sequence.poses, np.asarray(sequence.timestamps, dtype=np.float64))


def check_sample(sample: RealSample, data: Path, networks: dict[str, LoadedNetwork],
                 baseline: bool = True) -> dict[str, dict[str, float]]:
    """The figures of one sample: estimator name -> figures, for each of `networks` (name -> network) and, with
    `baseline`, the classic baseline."""
    sequence = sample.read(data)
    out = {name: network_figures(network, sequence) for name, network in networks.items()}
    if baseline:
        out["baseline"] = baseline_figures(sequence)
    return without_nan(out)


def check(data: Path, networks: dict[str, LoadedNetwork | None]) -> dict[str, Any]:
    """demo.json's `"real"`: sample key -> estimator -> figures, every sample of `REAL_SAMPLES`.

    Args:
        data: the real data folder (`REAL_DATA`).
        networks: layout (`kitti`, `tum`) -> the network that reads that layout's sample, or None where there
            is none: its `trained` and `untrained` rows are None then.
    """
    out: dict[str, Any] = {}
    for sample in REAL_SAMPLES:
        network = networks.get(sample.dataset)
        if network is None:
            out[sample.key] = {"trained": None, "untrained": None, **check_sample(sample, data, {})}
        else:
            out[sample.key] = check_sample(sample, data, {"trained": network, "untrained": untrained_twin(network)})
    return out


def layout_of(network: LoadedNetwork) -> str:
    """The layout (`kitti`, `tum`) of the frames a network trained on: its data's `layout` (rendered data), else
    the dataset its datamodule reads (`KittiDataModule` -> kitti)."""
    data = network.config.get("data") or {}
    layout = (data.get("init_args") or {}).get("layout")
    if layout is None:
        name = str(data.get("class_path", "")).rsplit(".", 1)[-1].lower()
        layout = next((s.dataset for s in REAL_SAMPLES if name.startswith(s.dataset)), None)
    if layout is None:
        raise DataError(f"no layout known for the network's data {data.get('class_path')!r}")
    return str(layout)


def networks_for(network: LoadedNetwork, weights: dict[str, Path] = WEIGHTS) -> dict[str, LoadedNetwork | None]:
    """Layout -> the network that reads its sample: `network` for its own layout, the shipped weights (`weights`)
    for the others, None where those are not there."""
    own = layout_of(network)
    return {layout: network if layout == own else (load_network(path) if path.is_file() else None)
            for layout, path in weights.items()}


COLUMNS = (("speed x truth", "speed_ratio", "{:.2f}"), ("speed spread %", "speed_spread", "{:.0%}"),
           ("turn deg", "turn_deg", "{:+.1f}"), ("rotation x truth", "rotation_ratio", "{:.2f}"),
           ("rot corr", "rot_corr", "{:.2f}"), ("yaw corr", "yaw_corr", "{:.2f}"),
           ("RPE m/s", "rpe_trans", "{:.3f}"), ("RPE deg/s", "rpe_rot", "{:.2f}"))


def real_table(real: dict[str, dict[str, dict[str, float] | None]]) -> Table:
    """One row per sample and estimator, and a `truth` row per sample with its own speed spread and turn.

    `real`: sample key -> estimator -> figures (None: the sample or the network was not available)."""
    table = Table(title="Real footage (../shared/data): per-frame motion against the truth")
    for header in ("sample", "estimate", *(c[0] for c in COLUMNS)):
        table.add_column(header, justify="left" if header in ("sample", "estimate") else "right")
    for key, rows in real.items():
        first = next((f for f in rows.values() if f), None)
        if first is not None:
            table.add_row(key, "truth", "1.00", _cell(first.get("gt_speed_spread"), "{:.0%}"),
                          _cell(first.get("gt_turn_deg"), "{:+.1f}"), "1.00", "", "", "", "")
        for name, figures in rows.items():
            cells = [_cell((figures or {}).get(q), fmt) for _, q, fmt in COLUMNS]
            table.add_row(key if first is None else "", name if figures else f"{name}: not available", *cells)
    return table


def _cell(value: float | None, fmt: str) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else fmt.format(value)
