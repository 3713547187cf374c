"""The LightningModule that trains and evaluates the visual odometry network.

Training and the window-level validation loss share `model_step`. Validation and test batches are
whole sequences (`dvo.data` yields them one at a time): the network runs over each with sliding
windows (`StreamingVO`, as at deployment), and the trajectory metrics of the foundation (KITTI drift
for KITTI-like sequences, TUM RPE for TUM-like ones, ATE for both) accumulate over the epoch.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import lightning as L
import torch
from lightning.pytorch.loggers import WandbLogger
from torch import nn

from dvo.checkpoint import load_network_weights
from dvo.data.augment import Augmentation
from dvo.datasets import PROFILES, profile
from dvo.errors import ConfigError, DataError
from dvo.jsonfile import write_json
from dvo.lit.memory_usage import MemoryUsage
from dvo.lit.optim import OptimConfig
from dvo.lit.sequence_metrics import SequenceMetrics
from dvo.model.losses import LossKind, LossWeights, Penalty, standardized_loss, vo_loss
from dvo.model.network import AdaptiveMemoryVO, VOOutput, choice
from dvo.model.streaming import StreamingVO
from dvo.plots import save, top_view
from dvo.trajectory import Trajectory, file_format, write_trajectory

if TYPE_CHECKING:
    from lightning.pytorch.utilities.types import OptimizerLRSchedulerConfig

    from dvo.data.sequence import SequenceReader
    from dvo.model.standardize import PoseStats

# The paper's rotation weight k of L_local and L_global per dataset (Section 4.1).
PAPER_ROTATION_WEIGHT = {name: p.rotation_weight for name, p in PROFILES.items()}  # KITTI 100, TUM 1
PAPER_SEQ_LEN = 11  # frames per window in the paper's training and testing
TRAJECTORY_DIR = "trajectories"  # the test trajectories in the run directory (`_write_trajectories`)
_STEP_SEED_STRIDE = 1_000_003  # augmentation seed of a step: seed * stride + step


def _thresholds(dataset: str, value: list[float]) -> tuple[float, float]:
    """`memory_thresholds[dataset]` checked: two non-negative numbers."""
    if len(value) != 2 or min(value) < 0:
        raise ConfigError(f"memory_thresholds[{dataset!r}] must be [theta_rot, theta_trans] >= 0, got {value}")
    return float(value[0]), float(value[1])


class NonFiniteLossError(RuntimeError):
    """The training loss became NaN or infinite; training stops before the bad update is saved."""


def fit_statistics(stats: PoseStats, readers: list[SequenceReader], skips: list[int]) -> None:
    """Fit the network's target statistics `stats` to the poses of the training split `readers`.

    Raises:
        DataError: no training sequence has poses, or they are too short for two relative poses (naming each).
    """
    posed = [r for r in readers if r.poses is not None]
    if not posed:
        raise DataError(f"the training split ({', '.join(r.name for r in readers)}) has no poses, and the network's "
                        "target statistics are fitted on them: test a trained checkpoint (--ckpt_path), which holds "
                        "its statistics, or train on sequences with ground truth")
    try:
        stats.fit([cast("torch.Tensor", r.poses) for r in posed], skips)
    except ValueError as err:
        frames = ", ".join(f"{r.name}: {len(r)} frame{'s' * (len(r) != 1)}" for r in posed)
        raise DataError(f"{err} ({frames}); every training sequence needs at least 2 frames") from None


class VOModule(L.LightningModule):
    """Visual odometry training: the paper's or the standardised loss, Adam(W), schedules, trajectory metrics.

    The encoder's FlowNetS weights (FlyingChairs pretraining) are an option of the network:
    `network.init_args.encoder_weights`.

    Args:
        network: the network (injected; `dvo.model.network.AdaptiveMemoryVO`).
        augmentation: device-side augmentation of training batches (also converts uint8 to float).
        loss: "paper" (default: L_local + L_global with plain norms and the rotation weight k, on the
            network's standardised outputs) or "standardized" (errors in units of the training split's
            spread, three terms; `dvo.model.losses`).
        loss_weights: weights {local, global, implied} of the standardised loss's terms (default 1 each).
        penalty: "mse" or "huber", the standardised loss's penalty; a research switch set by nothing (docs/model.md,
            "Research switches").
        standardize: fit the network's target statistics to the training split when a run starts from
            scratch (False keeps them as they are: the identity, or those of `init_from`).
        rotation_weight: k per dataset name (`batch["dataset"]`) of the paper's loss; paper: KITTI 100, TUM 1.
        memory_thresholds: [theta_rot (rad), theta_trans (m)] of the memory selection per dataset name,
            for runs that mix datasets (paper: KITTI [0.005, 0.6], TUM [0.01, 0.01]); a dataset not named
            uses the network's `theta_rot`, `theta_trans`. Applied in training and in every evaluation.
        lr: peak learning rate (paper 1e-4).
        betas: Adam betas (paper 0.9, 0.99).
        weight_decay: weight decay (paper 4e-4, coupled: `optimizer: adam`).
        decay_every: steps between learning-rate decays of the `step` schedule (paper 60,000).
        decay: factor of each decay (paper 0.5).
        optimizer: "adam" (the paper's) or "adamw" (decoupled weight decay); see `dvo.lit.optim`.
        schedule: "step" (the paper's) or "cosine" (to `min_lr_ratio * lr` at `trainer.max_steps`).
        warmup_steps: linear warm-up of the learning rate.
        min_lr_ratio: final learning rate of the cosine schedule, as a share of `lr`.
        init_from: a checkpoint of another run (or its run directory) whose network weights initialise this
            one when it starts training (staged training); unlike `--ckpt_path`, the step count, optimiser and
            schedule start afresh. Tensors it lacks (new modules) keep their initialisation.
        init_lr_scale: learning-rate multiplier of the tensors taken from `init_from` (the new ones get `lr`).
        eval_seq_len: window length of the sliding-window evaluation over whole sequences; None takes
            the training windows' length (`datamodule.seq_len`), else 11.
        compile_encoder: a `torch.compile` backend ("inductor"; "aot_eager" traces without generating code)
            for the FlowNetS encoder, compiled in place (the checkpoint's keys stay as they are), or None.
            Only the encoder: it holds most of the computation at fixed shapes, while the memory's selection
            of hidden states depends on the data. Kept only where it measures faster (docs/training.md).
        channels_last: the encoder's weights and activations in channels-last memory format (NHWC), which
            GPU convolutions in bf16 prefer. The values are the same up to float rounding.
    """

    def __init__(
        self,
        network: AdaptiveMemoryVO,
        augmentation: Augmentation | None = None,
        loss: str = "paper",
        loss_weights: dict[str, float] | None = None,
        penalty: str = "mse",
        standardize: bool = True,
        rotation_weight: dict[str, float] | None = None,
        memory_thresholds: dict[str, list[float]] | None = None,
        lr: float = 1e-4,
        betas: tuple[float, float] = (0.9, 0.99),
        weight_decay: float = 4e-4,
        decay_every: int = 60_000,
        decay: float = 0.5,
        optimizer: str = "adam",
        schedule: str = "step",
        warmup_steps: int = 0,
        min_lr_ratio: float = 0.0,
        init_from: str | None = None,
        init_lr_scale: float = 1.0,
        eval_seq_len: int | None = None,
        compile_encoder: str | None = None,
        channels_last: bool = False,
    ) -> None:
        super().__init__()
        # The injected modules' class_path configs are saved too (LightningCLI records them), so
        # `VOModule.load_from_checkpoint(path)` rebuilds the network without a config file. That is intended;
        # Lightning's advice against saving modules as hyperparameters is silenced here, and only here.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r"Attribute '(network|augmentation)' is an instance of")
            self.save_hyperparameters()
        self.network = network
        self.augmentation = augmentation if augmentation is not None else Augmentation()
        self.rotation_weight = dict(PAPER_ROTATION_WEIGHT if rotation_weight is None else rotation_weight)
        self.memory_thresholds = {name: _thresholds(name, value) for name, value in (memory_thresholds or {}).items()}
        self.loss_kind = choice(LossKind, loss, "loss")
        self.penalty = choice(Penalty, penalty, "penalty")
        weights = {"local": 1.0, "global": 1.0, "implied": 1.0, **(loss_weights or {})}
        if set(weights) != {"local", "global", "implied"} or min(weights.values()) < 0:
            raise ConfigError(f"loss_weights takes non-negative local, global, implied; got {loss_weights}")
        self.loss_weights = LossWeights(weights["local"], weights["global"], weights["implied"])
        self.optim = OptimConfig(lr, betas, weight_decay, decay_every, decay, optimizer, schedule, warmup_steps,
                                 min_lr_ratio)
        self.metrics = nn.ModuleDict({split: SequenceMetrics() for split in ("val", "test")})
        self._initialised: set[str] = set()  # names of the parameters taken from `init_from`
        self._memory_usage = MemoryUsage()  # of the evaluation windows since the last log
        if channels_last:
            self.network.encoder.use_channels_last()
        if compile_encoder is not None:
            self.network.encoder.compile(backend=compile_encoder)

    @property
    def eval_seq_len(self) -> int:
        """Window length of the sequence evaluation (see `eval_seq_len` in the class docstring)."""
        if self.hparams["eval_seq_len"] is not None:
            return self.hparams["eval_seq_len"]
        datamodule = getattr(self._trainer, "datamodule", None) if self._trainer is not None else None
        return getattr(datamodule, "seq_len", PAPER_SEQ_LEN)

    # ---------------------------------------------------------------------------------- setup
    def setup(self, stage: str) -> None:
        """`init_from`'s weights and the target statistics of the training split (training only).

        An evaluation (`validate`, `test`, `predict`) fits the statistics when it starts (`_fit_statistics`),
        after Lightning has loaded the checkpoint given (`--ckpt_path`), which brings its own: a test of a trained
        checkpoint never reads the training split. A resumed fit's checkpoint likewise replaces them."""
        if stage != "fit":
            return
        if self.hparams["init_from"]:
            loaded = set(load_network_weights(self.network, self.hparams["init_from"]))
            self._initialised = {f"network.{n}" for n, _ in self.network.named_parameters() if n in loaded}
        self._fit_statistics()
        if self.trainer.is_global_zero:
            Path(self.trainer.default_root_dir).mkdir(parents=True, exist_ok=True)
            write_json(Path(self.trainer.default_root_dir) / "target_stats.json", self.network.stats.as_dict())

    def _fit_statistics(self) -> None:
        """Fit the target statistics to the training split unless they are (a checkpoint's, or fitted before)."""
        if self.hparams["standardize"] and not bool(self.network.stats.fitted):
            datamodule = self.trainer.datamodule  # type: ignore[attr-defined]  # set by Lightning, not declared
            if datamodule is None:
                raise ConfigError("the target statistics are fitted on the training split of a datamodule: fit "
                                  "with `datamodule=`, or start from a network that has them (`init_from`, a "
                                  "checkpoint), or fit them first (`dvo.lit.vo_module.fit_statistics`)")
            fit_statistics(self.network.stats, datamodule.sequences("train"), getattr(datamodule, "skips", [1]))

    def on_validation_start(self) -> None:
        self._fit_statistics()

    def on_test_start(self) -> None:
        self._fit_statistics()

    def on_predict_start(self) -> None:
        self._fit_statistics()

    # ----------------------------------------------------------------------------------- data
    def on_after_batch_transfer(self, batch: dict[str, Any], dataloader_idx: int) -> dict[str, Any]:
        """Augment training batches; the random draws depend only on (seed, step), so a resumed run
        augments exactly as an uninterrupted one."""
        if self._trainer is None or not self.trainer.training:
            return self.augmentation(batch, train=False)
        devices = [self.device] if self.device.type == "cuda" else []
        with torch.random.fork_rng(devices=devices):
            torch.manual_seed(torch.initial_seed() * _STEP_SEED_STRIDE + self.global_step)
            return self.augmentation(batch, train=True)

    def _k(self, datasets: list[str]) -> torch.Tensor:
        """(B,) rotation weight of each sample from its dataset name."""
        missing = sorted(set(datasets) - set(self.rotation_weight))
        if missing:
            raise KeyError(f"no rotation weight for dataset(s) {missing}; set model.rotation_weight")
        return torch.tensor([self.rotation_weight[d] for d in datasets], device=self.device)

    def thresholds(self, dataset: str) -> tuple[float, float]:
        """(theta_rot, theta_trans) of the memory selection on a sequence of `dataset`."""
        return self.memory_thresholds.get(dataset, (self.network.theta_rot, self.network.theta_trans))

    def _batch_thresholds(self, datasets: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B,) theta_rot and (B,) theta_trans of each sample from its dataset name."""
        values = torch.tensor([self.thresholds(d) for d in datasets], device=self.device)
        return values[:, 0], values[:, 1]

    # ---------------------------------------------------------------------------------- steps
    def model_step(self, batch: dict[str, Any]) -> tuple[dict[str, torch.Tensor], VOOutput]:
        """Losses of a batch of windows: images (B,T,3,H,W) float, poses (B,T,4,4), rel_poses (B,T-1,4,4)."""
        motion = batch["rel_poses"] if self.network.memory_motion == "gt" else None
        out = self.network(batch["images"], motion=motion, thresholds=self._batch_thresholds(batch["dataset"]))
        rel_poses, poses = batch["rel_poses"].float(), batch["poses"].float()
        with torch.autocast(device_type=self.device.type, enabled=False):  # losses in float32
            if self.loss_kind is LossKind.PAPER:
                return vo_loss(out, rel_poses, poses, self._k(batch["dataset"])), out
            return standardized_loss(out, rel_poses, poses, self.network.stats, self.network.mode,
                                     self.loss_weights, self.penalty), out

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        losses, out = self.model_step(batch)
        loss = losses["total"]
        bad = not bool(torch.isfinite(loss))
        if self.trainer.strategy.reduce_boolean_decision(bad, all=False):
            raise NonFiniteLossError(
                f"training loss is {loss.item()} at step {self.global_step} (epoch {self.current_epoch}, "
                f"batch {batch_idx}); stopping. The last good checkpoint is kept in checkpoints/last.ckpt."
            )
        B = batch["images"].shape[0]
        logged = {"train/local": losses["local"], "train/global": losses["global_"]}
        if "implied" in losses:
            logged["train/implied"] = losses["implied"]
        if out.stored is not None:
            logged["train/memory_occupancy"] = out.stored.float().mean()
        self.log_dict(logged, batch_size=B)
        self.log("train/loss", loss, batch_size=B, prog_bar=True)
        return loss

    def _sequence_step(self, batch: dict[str, Any], split: str) -> None:
        """One whole sequence: images (1,N,3,H,W), poses (1,N,4,4), timestamps (1,N)."""
        est = self.predict_sequence(batch["images"][0], dataset=batch["dataset"][0])
        self._metrics(split).update(
            est, batch["poses"][0], batch["timestamps"][0], sequence=batch["sequence"][0], dataset=batch["dataset"][0]
        )

    def _metrics(self, split: str) -> SequenceMetrics:
        """The trajectory metrics of `split` ("val" or "test")."""
        return cast(SequenceMetrics, self.metrics[split])

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self._sequence_step(batch, "val")

    def test_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self._sequence_step(batch, "test")

    def predict_step(self, batch: dict[str, Any], batch_idx: int) -> dict[str, Any]:
        poses = self.predict_sequence(batch["images"][0], dataset=batch["dataset"][0])
        return {**{k: batch[k] for k in ("sequence", "dataset", "timestamps")}, "poses": poses[None]}

    @torch.no_grad()
    def predict_sequence(self, frames: torch.Tensor, seq_len: int | None = None, dataset: str = "") -> torch.Tensor:
        """Trajectory of a whole sequence of `dataset` with sliding windows: frames (N,3,H,W) float -> poses (N,4,4)."""
        stream = StreamingVO(self.network, window=seq_len or self.eval_seq_len, thresholds=self.thresholds(dataset),
                             on_window=self._memory_usage)
        return stream.run(frames)

    def _sum_over_ranks(self, sums: torch.Tensor) -> torch.Tensor:
        """(K,) host sums added over the DDP processes (on the module's device, as the backend wants)."""
        return self.trainer.strategy.reduce(sums.to(self.device), reduce_op="sum").cpu()

    def _log_metrics(self, split: str) -> None:
        values = self._metrics(split).compute()
        distributed = self._trainer is not None and self.trainer.world_size > 1
        values.update(self._memory_usage.compute(self._sum_over_ranks if distributed else None))
        self._memory_usage.reset()
        self.log_dict({f"{split}/{k}": v for k, v in values.items()}, sync_dist=False)
        self._plot_trajectories(split)
        if split == "test":
            self._write_trajectories()
        self._metrics(split).reset()

    def _plot_trajectories(self, split: str) -> None:
        """Top views of this rank's sequences on their dataset's plane: `plots/<split>-<seq>.png` in the run
        directory (the last one kept) and, when wandb logs the run, images under `<split>/trajectory/<seq>`."""
        if self._trainer is None or self.trainer.sanity_checking:
            return
        folder = Path(self.trainer.default_root_dir) / "plots"
        for sequence, (est, gt, _, dataset) in self._metrics(split).trajectories.items():
            title = f"{split} {sequence}" + (f", step {self.global_step}" if split == "val" else "")
            figure = top_view(gt[:, :3, 3], {"Estimate": est[:, :3, 3]}, profile(dataset).plane, title=title)
            path = save(figure, folder / f"{split}-{sequence}.png")
            for logger in self.loggers:
                if isinstance(logger, WandbLogger):
                    logger.log_image(key=f"{split}/trajectory/{sequence}", images=[str(path)], step=self.global_step)

    def _write_trajectories(self) -> None:
        """This rank's test sequences as trajectory files in their dataset's format, the estimate and the ground
        truth of the frames it read: `trajectories/<dataset>/{estimate,groundtruth}/<seq>.txt` in the run
        directory, the folders `dvo evaluate --est-dir ... --gt-dir ...` scores (and the official tools read)."""
        folder = Path(self.trainer.default_root_dir) / TRAJECTORY_DIR
        for sequence, (est, gt, timestamps, dataset) in self._metrics("test").trajectories.items():
            fmt = file_format("auto", dataset)
            for kind, poses in (("estimate", est), ("groundtruth", gt)):
                write_trajectory(folder / dataset / kind / f"{sequence}.txt", Trajectory(poses, timestamps), fmt)

    def on_validation_epoch_end(self) -> None:
        self._log_metrics("val")

    def on_test_epoch_end(self) -> None:
        self._log_metrics("test")

    def configure_optimizers(self) -> OptimizerLRSchedulerConfig:
        """The optimiser over two groups: tensors from `init_from` (lr times `init_lr_scale`) and the rest."""
        named = list(self.named_parameters())
        groups = [{"params": [p for n, p in named if n in self._initialised],
                   "lr_scale": self.hparams["init_lr_scale"]},
                  {"params": [p for n, p in named if n not in self._initialised]}]
        total = self.trainer.max_steps if self.trainer.max_steps > 0 else int(self.trainer.estimated_stepping_batches)
        return self.optim.build([g for g in groups if g["params"]], total)
