"""Sequence names are names (`dvo.names`): every command refuses one that would climb out of its folders, on one
line, before it reads or writes anything."""

from pathlib import Path

import pytest

from dvo.cli import main
from dvo.data.datamodules import KittiDataModule
from dvo.errors import ConfigError
from dvo.names import check_name, inside

HOSTILE = ["../x", "/abs", "..", "a/b", ""]


def one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


@pytest.mark.parametrize("name", HOSTILE)
def test_check_name_refuses_paths(name: str) -> None:
    with pytest.raises(ConfigError, match="sequence name"):
        check_name(name)


@pytest.mark.parametrize("name", ["06", "rgbd_dataset_freiburg1_rpy", "test-00", "a..b"])
def test_check_name_keeps_names(name: str) -> None:
    assert check_name(name) == name


def _commands(tmp_path: Path, name: str) -> dict[str, list[str]]:
    root, out = str(tmp_path / "root"), str(tmp_path / "out")
    return {
        "predict-seq": ["predict-seq", "--ckpt", "last.ckpt", "--dataset", "kitti", "--root", root,
                        "--sequences", name, "--out", out],
        "baseline": ["baseline", "--dataset", "tum", "--root", root, "--sequences", name, "--out", out],
        "evaluate": ["evaluate", "--gt-dir", root, "--est-dir", root, "--format", "kitti", "--sequences", name],
        "data prepare": ["data", "prepare", "--dataset", "kitti", "--root", root, "--size", "32x96",
                         "--sequences", name, "--cache-dir", out],
    }


@pytest.mark.parametrize("command", ["predict-seq", "baseline", "evaluate", "data prepare"])
@pytest.mark.parametrize("name", ["../x", "/abs"])
def test_every_command_refuses_a_path_as_sequence_name(command: str, name: str, tmp_path: Path, capsys) -> None:
    assert main(_commands(tmp_path, name)[command]) == 2
    assert repr(name) in one_line_error(capsys)
    assert not (tmp_path / "out").exists()


def test_a_datamodule_refuses_a_path_as_sequence_name(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"'\.\./x'"):
        KittiDataModule(str(tmp_path), train_sequences=["00", "../x"])


def test_inside_refuses_a_path_out_of_its_folder(tmp_path: Path) -> None:
    assert inside(tmp_path, tmp_path / "a.txt") == tmp_path / "a.txt"
    with pytest.raises(ConfigError, match="outside the output folder"):
        inside(tmp_path / "out", tmp_path / "out" / ".." / "a.txt")
    (tmp_path / "link").symlink_to("/")
    with pytest.raises(ConfigError, match="outside the output folder"):
        inside(tmp_path, tmp_path / "link" / "a.txt")
