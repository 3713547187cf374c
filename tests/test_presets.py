"""The files under conf/ and study/conf/ as their users give them to `dvo fit`: every preset and stage, each of the
study's experiments after the presets its comment names, every sweep cell (the platform's and the study's) and
search, parsed with `--print_config`; the values users rely on; the parts a preset names
(`trainer: trainer/paper.yaml`) and the groups it composes from a part (`base:`, dvo.lit.presets); conf/ holds no
evidence file."""

from __future__ import annotations

import contextlib
import functools
import io
import os
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from dvo.lit import cli as lit_cli
from dvo.lit.cli import lightning_main, options_error
from dvo.sweep import Sweep
from dvo.tune import Search

ROOT = Path(__file__).parents[1]
CONF = ROOT / "conf"
STUDY_CONF = ROOT / "study" / "conf"
GROUPS = ("trainer", "model", "data")


def _files(*patterns: str, under: Path = CONF) -> list[str]:
    """Files under `under` (conf/) matching `patterns`, as paths relative to the project root (as users and sweeps
    name them)."""
    return sorted(p.relative_to(ROOT).as_posix() for pattern in patterns for p in under.glob(pattern))


PRESETS = _files("*.yaml", "stages/*.yaml")
EXPERIMENTS = _files("experiments/*.yaml", under=STUDY_CONF)
PARTS = _files(*(f"{group}/*.yaml" for group in GROUPS))
SWEEPS = _files("sweeps/*.yaml") + _files("sweeps/*.yaml", under=STUDY_CONF)
SEARCHES = _files("tune/*.yaml")


@contextlib.contextmanager
def _working_directory(path: Path) -> Iterator[None]:
    """Inside, `path` is the working directory (the sweeps and experiments name conf/ files from the root)."""
    before = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(before)


@functools.cache
def _printed(args: tuple[str, ...], cwd: Path = ROOT) -> str:
    """What `dvo fit <args> --print_config` prints, run in `cwd`."""
    out, err = io.StringIO(), io.StringIO()
    with _working_directory(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            lightning_main(["fit", *args, "--print_config"])
        except SystemExit as stop:
            assert not stop.code, err.getvalue()
    return out.getvalue()


def resolved(*args: str, cwd: Path = ROOT) -> dict[str, Any]:
    """The configuration `dvo fit <args>` resolves, as a dict."""
    return yaml.safe_load(_printed(tuple(args), cwd))


def configs(*files: str) -> list[str]:
    return [arg for file in files for arg in ("--config", file)]


def raw(file: str) -> dict[str, Any]:
    """A conf/ file as written."""
    return yaml.safe_load((ROOT / file).read_text())


def leaves(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings as {dotted key: value}."""
    if not isinstance(value, dict):
        return {prefix: value}
    return {k: v for key, sub in value.items() for k, v in leaves(sub, f"{prefix}.{key}" if prefix else key).items()}


def test_conf_holds_what_a_user_runs_and_the_study_its_evidence():
    """conf/ keeps the presets, their parts, the platform's sweeps and searches (at most 30 files); every evidence
    file is the study's (study/conf/)."""
    in_conf = [p.relative_to(CONF).as_posix() for p in CONF.rglob("*.yaml")]
    assert len(in_conf) <= 30, len(in_conf)
    assert not [name for name in in_conf if "evidence" in name or name.startswith("experiments/")]
    assert EXPERIMENTS and all(Path(name).name.startswith("evidence") for name in EXPERIMENTS)
    assert all(Path(name).name.startswith("evidence_") for name in SWEEPS if name.startswith("study/"))


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_parses_with_its_parts_loaded(preset):
    config = resolved(*configs(preset))
    for group in GROUPS:
        assert isinstance(config[group], dict), f"{preset}: {group} is {config[group]!r}"
    assert {"class_path", "init_args"} <= set(config["model"]) and {"class_path", "init_args"} <= set(config["data"])


@pytest.mark.parametrize("preset", PRESETS)
def test_a_preset_finds_its_parts_from_any_working_directory(preset, tmp_path):
    """Part paths are relative to the preset's own file, not to where `dvo` runs."""
    assert resolved(*configs(str(ROOT / preset)), cwd=tmp_path) == resolved(*configs(preset))


def _after(experiment: str) -> list[list[str]]:
    """The config lists an experiment goes after, from its `# After: A, or B then C` line."""
    (line,) = [line for line in (ROOT / experiment).read_text().splitlines() if line.startswith("# After:")]
    return [alternative.split(" then ") for alternative in line.removeprefix("# After:").strip().split(", or ")]


EXPERIMENT_RUNS = [(base, experiment) for experiment in EXPERIMENTS for base in _after(experiment)]


@pytest.mark.parametrize(("base", "experiment"), EXPERIMENT_RUNS,
                         ids=[" ".join([*b, e]) for b, e in EXPERIMENT_RUNS])
def test_every_experiment_applies_after_the_presets_its_comment_names(base, experiment):
    config = leaves(resolved(*configs(*base, experiment)))
    for key, value in leaves(raw(experiment)).items():
        assert config[key] == value, key


def test_the_demo_preset():
    config = resolved(*configs("conf/demo.yaml"))
    trainer, model, data = config["trainer"], config["model"]["init_args"], config["data"]["init_args"]
    network = model["network"]["init_args"]
    assert (network["mode"], network["width"], trainer["max_steps"]) == ("full", 0.125, 400)
    assert (trainer["accelerator"], trainer["deterministic"], trainer["val_check_interval"]) == ("cpu", True, 200)
    assert (network["refining_output"], network["memory_size"], network["theta_trans"]) == ("residual", 5, 2.5)
    assert (model["loss"], model["lr"], model["init_from"], model["init_lr_scale"]) == ("standardized", 1e-3, None, 0.3)
    assert (data["seq_len"], data["stride"], data["batch_size"], data["image_size"]) == (11, 2, 8, [64, 192])
    assert (config["monitor"], config["save_every_n_steps"], config["seed_everything"]) == ("val/t_rel", 200, 0)


def test_the_demo_stages():
    pairs, flow = resolved(*configs("conf/stages/demo_pairs.yaml")), resolved(*configs("conf/stages/demo_flow.yaml"))
    assert pairs["model"]["init_args"]["network"]["init_args"]["mode"] == "tracking"
    assert (pairs["data"]["init_args"]["seq_len"], pairs["data"]["init_args"]["batch_size"]) == (2, 32)
    assert pairs["trainer"]["max_steps"] == flow["trainer"]["max_steps"] == 1500
    flownet = flow["model"]["init_args"]["network"]
    assert (flownet["class_path"], flownet["init_args"]["width"], flownet["init_args"]["batch_norm"]) == (
        "dvo.model.flownet.FlowNetS", 0.125, True)
    assert flow["monitor"] == "val/epe"


def test_the_paper_presets():
    """Section 4.1 of the paper: lr 1e-4 halved every 60,000 iterations, Adam (0.9, 0.99), weight decay 4e-4,
    1280x384 KITTI frames in 11-frame windows, batch 4, k = 100, memory of 11 slots, 150,000 iterations."""
    kitti = resolved(*configs("conf/kitti_paper.yaml"))
    model, data = kitti["model"]["init_args"], kitti["data"]["init_args"]
    network = model["network"]["init_args"]
    assert (model["lr"], model["decay_every"], model["decay"]) == (1e-4, 60000, 0.5)
    assert (model["betas"], model["weight_decay"], model["loss"]) == ([0.9, 0.99], 4e-4, "paper")
    assert (data["image_size"], data["seq_len"], data["batch_size"]) == ([384, 1280], 11, 4)
    assert data["train_sequences"] == ["00", "02", "08", "09"]
    assert (model["rotation_weight"]["kitti"], network["memory_size"], network["theta_rot"]) == (100.0, 11, 0.005)
    assert (kitti["trainer"]["max_steps"], kitti["trainer"]["precision"]) == (150000, "32-true")
    tum = resolved(*configs("conf/tum_paper.yaml"))
    network = tum["model"]["init_args"]["network"]["init_args"]
    assert (network["theta_rot"], network["theta_trans"], tum["model"]["init_args"]["lr"]) == (0.01, 0.01, 1e-4)
    assert (tum["data"]["init_args"]["image_size"], tum["monitor"]) == ([384, 512], "val/rpe_trans")


def test_the_paper_trainer_is_one_part():
    """tum_paper and mixed name conf/trainer/paper.yaml; kitti_paper and chairs_pretrain take it as their `base`
    with their one change."""
    part = raw("conf/trainer/paper.yaml")
    trainers = {preset: resolved(*configs(preset))["trainer"] for preset in (
        "conf/tum_paper.yaml", "conf/mixed.yaml", "conf/kitti_paper.yaml", "conf/chairs_pretrain.yaml")}
    assert raw("conf/tum_paper.yaml")["trainer"] == raw("conf/mixed.yaml")["trainer"] == "trainer/paper.yaml"
    assert {key: trainers["conf/tum_paper.yaml"][key] for key in part} == part
    for preset, changed in (("conf/kitti_paper.yaml", {"precision": "32-true"}),
                            ("conf/chairs_pretrain.yaml", {"max_steps": 300000})):
        assert raw(preset)["trainer"] == {"base": "trainer/paper.yaml", **changed}
        assert trainers[preset] == {**trainers["conf/tum_paper.yaml"], **changed}


# (preset, group, the keys it overrides): groups a preset composes from the part its `base` names.
COMPOSED = [(preset, group, {key for key in leaves(value) if key != "base"})
            for preset in PRESETS for group, value in raw(preset).items()
            if group in GROUPS and isinstance(value, dict) and "base" in value]


def test_the_stages_compose_their_groups():
    assert {(preset, group) for preset, group, _ in COMPOSED} >= {
        ("conf/stages/demo_pairs.yaml", "trainer"), ("conf/stages/demo_pairs.yaml", "data"),
        ("conf/stages/demo_flow.yaml", "trainer"), ("conf/kitti_paper.yaml", "trainer")}


@pytest.mark.parametrize(("preset", "group", "changed"), COMPOSED, ids=[f"{p} {g}" for p, g, _ in COMPOSED])
def test_a_composed_group_resolves_to_its_part_with_its_overrides(preset, group, changed):
    """The resolved group is what naming the part gives, but for the keys the preset overrides."""
    given = raw(preset)[group]
    part = (ROOT / preset).parent / given["base"]
    named, composed = leaves(resolved(*configs(preset), f"--{group}", str(part))[group]), leaves(
        resolved(*configs(preset))[group])
    assert {key for key in named if named[key] != composed[key]} <= changed
    assert {key: composed[key] for key in changed} == {key: value for key, value in leaves(given).items()
                                                        if key != "base"}


def test_bases_nest_and_a_missing_base_is_one_line(tmp_path):
    """A part may name a `base` itself (relative to its own file); a missing one is an options error."""
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "short.yaml").write_text("base: ../trainer/cpu_demo.yaml\nmax_steps: 30\n")
    (tmp_path / "trainer").mkdir()
    (tmp_path / "trainer" / "cpu_demo.yaml").write_text((CONF / "trainer" / "cpu_demo.yaml").read_text())
    preset = tmp_path / "preset.yaml"
    preset.write_text(f"trainer:\n  base: parts/short.yaml\n  log_every_n_steps: 3\nmodel: {CONF}/model/demo.yaml\n"
                      f"data: {CONF}/data/synthetic_kitti.yaml\n")
    trainer = resolved(*configs(str(preset)), cwd=tmp_path)["trainer"]
    assert (trainer["max_steps"], trainer["log_every_n_steps"], trainer["val_check_interval"]) == (30, 3, 200)
    preset.write_text(preset.read_text().replace("parts/short.yaml", "parts/none.yaml"))
    with _working_directory(tmp_path):
        error = options_error(["fit", *configs(str(preset))])
    assert error is not None and "parts/none.yaml" in error and "\n" not in error


def test_every_part_is_named_by_a_preset():
    named = {(ROOT / preset).parent.joinpath(value if isinstance(value, str) else value["base"]).resolve()
             .relative_to(ROOT).as_posix()
             for preset in PRESETS for group, value in raw(preset).items()
             if group in GROUPS and (isinstance(value, str) or "base" in value)}
    assert named == set(PARTS)


def test_later_configs_and_dotted_options_override_the_parts():
    config = resolved(*configs("conf/demo.yaml", "study/conf/experiments/evidence.yaml"), "--trainer.max_steps", "7",
                      "--model.init_args.network.init_args.mode", "no_temporal", "--data.init_args.seq_len", "5",
                      "--model.init_args.lr", "0.5", "--monitor", "val/ate", "--seed_everything", "3")
    assert (config["trainer"]["max_steps"], config["trainer"]["enable_progress_bar"]) == (7, False)
    assert config["model"]["init_args"]["network"]["init_args"]["mode"] == "no_temporal"
    assert (config["model"]["init_args"]["lr"], config["model"]["init_args"]["network"]["init_args"]["width"]) == (
        0.5, 0.125)
    assert (config["data"]["init_args"]["seq_len"], config["data"]["init_args"]["test_count"]) == (5, 6)
    assert (config["monitor"], config["seed_everything"]) == ("val/ate", 3)
    kitti = resolved(*configs("conf/kitti_paper.yaml"), "--trainer.precision", "bf16-mixed")
    assert kitti["trainer"]["precision"] == "bf16-mixed"


class _ParsedError(Exception):
    """Raised in place of instantiating the classes: what a run of the parsed options would be named and store."""

    def __init__(self, name: str, checkpoint: dict[str, Any]) -> None:
        super().__init__(name)
        self.name, self.checkpoint = name, checkpoint


def _run(monkeypatch: pytest.MonkeyPatch, *args: str) -> _ParsedError:
    """The run name of `dvo fit <args>` and the options its RunConfigCallback writes into every checkpoint."""

    def stop(cli: lit_cli.DvoCLI) -> None:
        checkpoint: dict[str, Any] = {}
        lit_cli.RunConfigCallback.on_save_checkpoint(types.SimpleNamespace(config=cli.config[cli.subcommand]),
                                                     None, None, checkpoint)
        raise _ParsedError(cli.run.name, checkpoint)

    monkeypatch.setattr(lit_cli.DvoCLI, "before_instantiate_classes", stop)
    with pytest.raises(_ParsedError) as parsed, _working_directory(ROOT):
        lightning_main(["fit", *args])
    return parsed.value


@pytest.mark.parametrize("preset", ["conf/demo.yaml", "conf/kitti_paper.yaml"])
def test_a_run_depends_on_the_values_of_its_preset_not_on_its_parts(preset, monkeypatch, tmp_path):
    """The default run name (`<stem>-<hash of the options>`) and the data options in the checkpoints are those of
    the same options written in one file: naming a part changes neither."""
    whole = tmp_path / Path(preset).name
    whole.write_text(_printed(tuple(configs(preset))))
    composed, written = _run(monkeypatch, *configs(preset)), _run(monkeypatch, *configs(str(whole)))
    assert (composed.name, composed.checkpoint) == (written.name, written.checkpoint)


@pytest.mark.parametrize("sweep_file", SWEEPS)
def test_every_committed_sweep_parses_in_every_cell(sweep_file):
    """Each cell's `dvo fit` options parse as `dvo sweep` checks them before running (`--dry-run`), and the
    sweep names presets and experiments only, never a part."""
    sweep = Sweep.load(ROOT / sweep_file)
    assert set(sweep.configs) <= set(PRESETS) | set(EXPERIMENTS), sweep.configs
    with _working_directory(ROOT):
        for _, spec in sweep.cells("runs", []):
            assert options_error(spec.arguments("fit")) is None, spec.name


@pytest.mark.parametrize("search_file", SEARCHES)
def test_every_committed_search_parses(search_file):
    """A search's `dvo fit` options at its first point parse, as `dvo tune` checks them before the study."""
    search = Search.load(ROOT / search_file)
    assert set(search.configs) <= set(PRESETS) | set(EXPERIMENTS), search.configs
    with _working_directory(ROOT):
        assert options_error(search.spec("check", search.first_point(), [], "runs").arguments("fit")) is None



def test_the_tum_synthetic_presets():
    """The TUM-layout network's chain: rendered hand-held rooms at the Kinect's 4:3 and 30 Hz, all three stages on
    the same data and camera, memory thresholds of hand-held motion."""
    final, pairs, flow = (resolved(*configs(f)) for f in ("conf/tum_synthetic.yaml",
                                                          "conf/stages/tum_synthetic_pairs.yaml",
                                                          "conf/stages/tum_synthetic_flow.yaml"))
    data, pair_data, flow_data = (c["data"]["init_args"] for c in (final, pairs, flow))
    assert (data["layout"], data["motion"], data["image_size"], data["frame_step"]) == (
        "tum", "handheld-turns", [96, 128], 1)
    assert {k: v for k, v in pair_data.items() if k not in ("seq_len", "stride", "batch_size")} == {
        k: v for k, v in data.items() if k not in ("seq_len", "stride", "batch_size")}
    assert (flow_data["motion"], flow_data["image_size"]) == ("handheld-turns", [96, 128])
    assert flow_data["seed"] != data["seed"]
    network = final["model"]["init_args"]["network"]["init_args"]
    assert (network["mode"], network["theta_rot"], network["theta_trans"]) == ("full", 0.03, 0.05)
    assert final["monitor"] == pairs["monitor"] == "val/rpe_trans"


@pytest.mark.parametrize(("stage", "photometric"), [("conf/demo.yaml", True), ("conf/stages/demo_pairs.yaml", True),
                                                   ("conf/stages/demo_flow.yaml", False)])
def test_the_demo_stages_carry_the_real_footage_recipe(stage, photometric, tmp_path):
    """The demo's stages are their model files but for the real-footage recipe the shipped KITTI network was
    trained with (study/real-footage/README.md): local contrast normalisation in the encoder, in stages 1 and 2
    gamma and sensor noise in the augmentation; nothing else of the model changes."""
    folder = ROOT / Path(stage).parent

    def absolute(value: Any) -> Any:  # the stage's file names, from its folder
        if isinstance(value, dict):
            return {key: absolute(sub) for key, sub in value.items()}
        return str(folder / value) if isinstance(value, str) and value.endswith(".yaml") else value

    written = absolute(raw(stage))
    plain = tmp_path / "plain.yaml"  # the stage with its model file as it is
    plain.write_text(yaml.safe_dump({**written, "model": written["model"]["base"]}))
    augmentation = "model.init_args.augmentation.init_args"
    changed = {"model.init_args.network.init_args.input_norm": "local"}
    changed |= {f"{augmentation}.gamma": 0.7, f"{augmentation}.noise": 0.03} if photometric else {}
    ours = leaves(resolved(*configs(stage)))
    base = leaves(resolved("--config", str(plain)))
    assert {k: v for k, v in ours.items() if ours[k] != base.get(k)} == changed
