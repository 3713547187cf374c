"""The training platform through its real entry point (`dvo.cli.main`), on CPU, tiny configs."""

from __future__ import annotations

import csv
import json
import os
import signal
import time
from pathlib import Path

import pytest
import torch

from dvo.cli import main


def _runs(args: list[str]) -> Path:
    return Path(args[args.index("--runs_dir") + 1])


def _weights(path: Path) -> dict[str, torch.Tensor]:
    return torch.load(path, map_location="cpu", weights_only=False)["state_dict"]


def test_fit_writes_a_complete_run_directory(tiny_fit_args):
    assert main(["fit", *tiny_fit_args, "--name", "fit"]) == 0
    run = _runs(tiny_fit_args) / "fit"
    files = ("config.yaml", "checkpoints/last.ckpt", "checkpoints/best.ckpt", "csv/version_0/metrics.csv")
    files += ("results.json",)
    for name in files:
        assert (run / name).is_file(), name
    results = json.loads((run / "results.json").read_text())
    assert results["fit"]["status"] == "finished" and results["fit"]["global_step"] == 6
    assert {"val/t_rel", "val/r_rel", "val/ate"} <= set(results["fit"]["val"])
    rows = list(csv.DictReader((run / "csv" / "version_0" / "metrics.csv").open()))
    assert any(r.get("train/loss") for r in rows) and any(r.get("val/ate") for r in rows)
    assert torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)["global_step"] == 6
    from dvo.lit.vo_module import VOModule

    module = VOModule.load_from_checkpoint(run / "checkpoints" / "last.ckpt")  # no config file needed
    assert module.network.encoder.conv1[0].out_channels == 4  # width 1/16 of FlowNetS's 64


def test_run_name_is_deterministic_and_relaunch_resumes(tiny_fit_args, capsys):
    assert main(["fit", *tiny_fit_args]) == 0
    (run,) = (_runs(tiny_fit_args)).iterdir()
    assert run.name.startswith("demo-")
    before = json.loads((run / "results.json").read_text())["fit"]
    assert main(["fit", *tiny_fit_args]) == 0  # finished: resumes at step 6 and stops at once
    assert f"resuming {run.name}" in capsys.readouterr().err
    assert torch.load(run / "checkpoints" / "last.ckpt", weights_only=False)["global_step"] == 6
    after = json.loads((run / "results.json").read_text(), parse_constant=lambda c: pytest.fail(f"bare {c}"))
    assert after["fit"]["val"] == before["val"] != {}  # the relaunch validated nothing and kept the values


class CrashError(RuntimeError):
    """Stands for a process killed in the middle of training."""


@pytest.mark.parametrize("stop", ["crash", "ctrl_c", "sigterm"])
def test_resume_mid_epoch_gives_identical_weights(tiny_fit_args, monkeypatch, stop):
    """Train 8 steps straight; or stop during step 6 and relaunch: the same weights. A crash loses step 5
    (last.ckpt from step 4); Ctrl+C finishes step 6, saves it, exits 1 and records `stopped`; SIGTERM (a
    scheduler's requeue) the same with exit status 143."""
    from dvo.lit.vo_module import VOModule

    common = [*tiny_fit_args, "--trainer.max_steps", "8", "--save_every_n_steps", "4"]
    assert main(["fit", *common, "--name", "straight"]) == 0
    real_step = VOModule.training_step

    def stopping(self, batch, batch_idx):
        if self.global_step == 5:
            if stop == "crash":
                raise CrashError("killed")
            os.kill(os.getpid(), signal.SIGINT if stop == "ctrl_c" else signal.SIGTERM)  # handled at the step's end
        return real_step(self, batch, batch_idx)

    monkeypatch.setattr(VOModule, "training_step", stopping)
    if stop == "sigterm":
        assert main(["fit", *common, "--name", "halted"]) == 143
    else:
        with pytest.raises(CrashError if stop == "crash" else SystemExit) as stopped:
            main(["fit", *common, "--name", "halted"])
    run = _runs(tiny_fit_args) / "halted"
    last = run / "checkpoints" / "last.ckpt"
    assert torch.load(last, weights_only=False)["global_step"] == (4 if stop == "crash" else 6)
    fit = json.loads((run / "results.json").read_text())["fit"]
    assert fit["status"] == ("failed" if stop == "crash" else "stopped") and fit["reason"]
    if stop == "ctrl_c":
        assert stopped.value.code == 1
        signal.signal(signal.SIGINT, signal.getsignal(signal.SIGINT))  # after the run Ctrl+C is plain again
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
    monkeypatch.setattr(VOModule, "training_step", real_step)
    assert main(["fit", *common, "--name", "halted"]) == 0
    assert json.loads((run / "results.json").read_text())["fit"]["status"] == "finished"
    a = _weights(_runs(tiny_fit_args) / "straight" / "checkpoints" / "last.ckpt")
    b = _weights(last)
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)


def test_nan_loss_stops_with_the_step_and_keeps_the_last_good_checkpoint(tiny_fit_args, monkeypatch):
    from dvo.lit import vo_module

    assert main(["fit", *tiny_fit_args, "--name", "nan", "--trainer.max_steps", "3"]) == 0
    last = _runs(tiny_fit_args) / "nan" / "checkpoints" / "last.ckpt"
    good = _weights(last)
    real = vo_module.standardized_loss  # the demo preset's loss

    def poisoned(*args, **kwargs):
        losses = real(*args, **kwargs)
        return {**losses, "total": losses["total"] * float("nan")}

    monkeypatch.setattr(vo_module, "standardized_loss", poisoned)
    with pytest.raises(vo_module.NonFiniteLossError, match="at step 3"):
        main(["fit", *tiny_fit_args, "--name", "nan", "--trainer.max_steps", "6"])
    after = _weights(last)
    assert all(torch.equal(good[k], after[k]) for k in good)


def test_wrong_option_gets_a_clear_message(tiny_fit_args, capsys):
    """The short usage line and the option on one line, not jsonargparse's page of usage."""
    assert main(["fit", *tiny_fit_args, "--model.init_args.network.init_args.widht", "1"]) == 2
    usage, error = capsys.readouterr().err.strip().splitlines()
    assert usage.startswith("usage: dvo fit [--config FILE]") and "widht" in error


def test_print_config_shows_the_resolved_preset(tiny_fit_args, capsys):
    with pytest.raises(SystemExit):
        main(["fit", *tiny_fit_args, "--print_config"])
    out = capsys.readouterr().out
    assert "dvo.model.network.AdaptiveMemoryVO" in out and "seq_len: 5" in out


def test_test_subcommand_writes_test_metrics_and_the_trajectories_they_score(tiny_fit_args, tmp_path):
    assert main(["fit", *tiny_fit_args, "--name", "t"]) == 0
    assert main(["test", *tiny_fit_args, "--name", "t", "--ckpt_path", "last"]) == 0
    run = _runs(tiny_fit_args) / "t"
    results = json.loads((run / "results.json").read_text())
    assert {"test/t_rel", "test/r_rel", "test/ate"} <= set(results["test"])
    sequences = sorted(k.split("/")[-1] for k in results["test"] if k.startswith("test/ate/"))
    assert sequences and any(k.startswith("test/t_rel/") for k in results["test"])
    # The written files are what the run scored: `dvo evaluate` on them gives the logged per-sequence ATE.
    folder = run / "trajectories" / "kitti"
    assert sorted(p.stem for p in (folder / "estimate").glob("*.txt")) == sequences
    out = tmp_path / "evaluate.json"
    assert main(["evaluate", "--gt-dir", str(folder / "groundtruth"), "--est-dir", str(folder / "estimate"),
                 "--format", "kitti", "--json", str(out)]) == 0
    scored = json.loads(out.read_text())["sequences"]
    for name in sequences:
        assert scored[name]["ate"] == pytest.approx(results["test"][f"test/ate/{name}"], rel=1e-4)


@pytest.mark.parametrize(("key", "value"), [("batch_size", "0"), ("batch_size", "-1"), ("num_workers", "-1")])
def test_loader_options_out_of_range_fail_before_anything_is_written(tiny_fit_args, key, value, capsys):
    assert main(["fit", *tiny_fit_args, "--name", "bad", f"--data.init_args.{key}", value]) == 2
    err = capsys.readouterr().err
    assert f'Parser key "{key}"' in err and f"{value} does not conform" in err
    assert not (_runs(tiny_fit_args) / "bad").exists()


def test_progress_bar_of_a_step_limited_fit(tiny_fit_args, capsys):
    args = [*tiny_fit_args, "--trainer.enable_progress_bar", "true", "--trainer.max_steps", "2"]
    assert main(["fit", *args, "--name", "bar", "--trainer.val_check_interval", "2"]) == 0
    out = capsys.readouterr().out
    assert "Epoch 0 of max_steps 2" in out and "/-2" not in out


def test_compiled_channels_last_encoder_trains_and_resumes(tiny_fit_args):
    """The GPU-path options on the CPU: a fit with the encoder compiled (the aot_eager backend, which traces
    as inductor does without generating code) in channels-last format trains, saves, and its checkpoint
    loads into a plain network."""
    from dvo.lit.vo_module import VOModule

    options = ["--model.init_args.compile_encoder", "aot_eager", "--model.init_args.channels_last", "true",
               "--trainer.max_steps", "2", "--trainer.val_check_interval", "2", "--name", "compiled"]
    assert main(["fit", *tiny_fit_args, *options]) == 0
    last = _runs(tiny_fit_args) / "compiled" / "checkpoints" / "last.ckpt"
    assert torch.load(last, weights_only=False)["global_step"] == 2
    plain = VOModule.load_from_checkpoint(last, compile_encoder=None, channels_last=False)
    assert not plain.network.encoder.conv1[0].weight.is_contiguous(memory_format=torch.channels_last)
