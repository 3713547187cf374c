"""Commands on a full disk, a read-only disk, and an `--out` that is a file: one line naming the file, exit status
2, no traceback, nothing partial (the writers: `dvo.atomic`, tests/test_atomic.py)."""

import re
from pathlib import Path

import pytest

from dvo.cli import main
from tests.data.kitti.data import write_kitti


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err.strip()


def _predict(tiny_run: Path, tiny_synthetic: dict[str, str], out: Path) -> list[str]:
    root = next(Path(tiny_synthetic["root"]).glob("kitti-car-3x160-*"))
    return ["predict-seq", "--ckpt", str(tiny_run / "checkpoints" / "last.ckpt"), "--dataset", "kitti",
            "--root", str(root), "--sequences", "02", "--out", str(out), "--device", "cpu"]


def test_predict_seq_on_a_full_disk(tiny_run: Path, tiny_synthetic: dict[str, str], full_disk: Path,
                                    capsys) -> None:
    assert main(_predict(tiny_run, tiny_synthetic, full_disk / "out")) == 2
    assert _one_line(capsys).endswith(f"cannot write {full_disk}/out/02.txt: no space left on device (0 MiB free)")
    assert list((full_disk / "out").iterdir()) == []


def test_predict_seq_on_a_read_only_disk(tiny_run: Path, tiny_synthetic: dict[str, str], read_only: Path,
                                         capsys) -> None:
    assert main(_predict(tiny_run, tiny_synthetic, read_only / "out")) == 2
    assert _one_line(capsys).endswith(f"cannot write {read_only}/out/02.txt: read-only file system")


def test_predict_seq_out_is_a_file(tiny_run: Path, tiny_synthetic: dict[str, str], tmp_path: Path, capsys) -> None:
    (tmp_path / "F").write_text("mine\n")
    assert main(_predict(tiny_run, tiny_synthetic, tmp_path / "F")) == 2
    assert _one_line(capsys).endswith(f"cannot write {tmp_path}/F: {tmp_path}/F is a file, not a folder")
    assert (tmp_path / "F").read_text() == "mine\n"


def test_export_on_a_full_disk(tiny_run: Path, full_disk: Path, capsys) -> None:
    """torch.export's archive writer aborts the process on a failed write of a file: it writes a buffer."""
    out = full_disk / "vo.pt2"
    assert main(["export", "--ckpt", str(tiny_run), "--format", "torch-export", "--out", str(out)]) == 2
    assert f"cannot write {out}: no space left on device" in _one_line(capsys)
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_export_on_a_read_only_disk(tiny_run: Path, read_only: Path, capsys) -> None:
    out = read_only / "vo.pt2"
    assert main(["export", "--ckpt", str(tiny_run), "--format", "torch-export", "--out", str(out)]) == 2
    assert _one_line(capsys).endswith(f"cannot write {out}: read-only file system")


@pytest.mark.parametrize(("disk", "reason"), [("small_disk", r"checkpoints/\w+\.ckpt: no space left on device"),
                                            ("read_only", "lock: read-only file system")])
def test_fit_on_a_small_or_read_only_disk(tiny_fit_args: list[str], disk: str, reason: str, request, capsys) -> None:
    folder = request.getfixturevalue(disk)
    args = [*tiny_fit_args, "--name", "r"]
    args[args.index("--runs_dir") + 1] = str(folder / "runs")
    assert main(["fit", *args]) == 2
    assert re.search(f"^dvo fit: error: cannot write {folder}/runs/r/{reason}", _one_line(capsys))
    assert not [p for p in folder.rglob("*") if p.name.startswith(".") or p.suffix == ".ckpt"]


def test_data_prepare_on_a_small_disk(small_disk: Path, tmp_path: Path, capsys) -> None:
    """A cache larger than the room left: its room is claimed before the memory map is written (which would die
    of SIGBUS on a full tmpfs), so it is one line, and no partial cache is left."""
    write_kitti(tmp_path / "kitti")
    assert main(["data", "prepare", "--dataset", "kitti", "--root", str(tmp_path / "kitti"), "--size", "256x256",
                 "--cache-dir", str(small_disk / "cache")]) == 2
    cache = f"{small_disk}/cache/kitti-00-256x256-.*\\.npy"
    assert re.search(f"cannot write {cache}: no space left on device", _one_line(capsys))
    assert list((small_disk / "cache").iterdir()) == []


def test_a_fit_that_fails_on_a_write_states_it_in_results_json_in_the_same_words(tmp_path: Path) -> None:
    """results.json's `reason` of a failed fit is the line `dvo fit` prints (`dvo.atomic.write_error`)."""
    import errno

    from dvo.atomic import write_error
    from dvo.lit.callbacks import _reason

    failed = OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "last.ckpt"))
    assert _reason(failed) == str(write_error(failed))
    assert _reason(failed).startswith(f"cannot write {tmp_path}/last.ckpt: no space left on device (")
