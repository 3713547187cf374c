"""One way to write files (`dvo.atomic`): every writer writes a temporary file beside its target and renames it;
a full disk, a read-only file system or a refused permission is one line naming the file, and leaves nothing
partial: the previous file or none. Faults are injected by patching `os.fsync` (ENOSPC, as a file system with
delayed allocation reports it) and `os.open` (EROFS and EACCES, where a read-only folder refuses a new file), and,
where the test may mount one, on a real full or read-only tmpfs (conftest's `full_disk`, `read_only`)."""

import errno
import os
import socket
import subprocess
from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
import torch

from dvo import atomic, plots, tables
from dvo.attention import AttentionRecord
from dvo.checkpoint import atomic_torch_save
from dvo.cli import main
from dvo.errors import WriteError
from dvo.jsonfile import write_json
from dvo.trajectory import Trajectory, write_trajectory

PREVIOUS = b"previous content\n"


def _trajectory() -> Trajectory:
    return Trajectory(torch.eye(4, dtype=torch.float64).repeat(3, 1, 1), torch.arange(3, dtype=torch.float64))


def _figure(path: Path) -> None:
    figure, axes = plt.subplots()
    axes.plot([0, 1], [0, 1])
    plots.save(figure, path)


WRITERS: dict[str, tuple[str, Callable[[Path], object]]] = {  # name -> (file name, writer of that file)
    "kitti trajectory": ("00.txt", lambda p: write_trajectory(p, _trajectory(), "kitti")),
    "tum trajectory": ("00.txt", lambda p: write_trajectory(p, _trajectory(), "tum")),
    "json": ("00.json", lambda p: write_json(p, {"t_rel": float("nan")})),
    "plot": ("00.png", _figure),
    "attention": ("00_attention.npz", lambda p: AttentionRecord(np.zeros((1, 2)), np.zeros((1, 2)),
                                                                 np.zeros((1, 2), dtype=np.int64)).save(p)),
    "csv": ("kitti.csv", lambda p: tables.write_csv(p, ["a"], [{"a": 1}])),
    "checkpoint": ("last.ckpt", lambda p: atomic_torch_save({"w": torch.zeros(3)}, p)),
    "text": ("report.md", lambda p: atomic.write_text(p, "# report\n")),
}


def _fail_fsync(monkeypatch: pytest.MonkeyPatch) -> None:
    def fsync(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", fsync)


def _fail_open_under(monkeypatch: pytest.MonkeyPatch, folder: Path, code: int) -> None:
    """`os.open` refuses to create files under `folder` with `code`, as a read-only folder does."""
    real = os.open

    def open_(path, flags, *args, **kwargs):
        if flags & os.O_CREAT and Path(os.fsdecode(path)).resolve().is_relative_to(folder.resolve()):
            raise OSError(code, os.strerror(code), os.fsdecode(path))
        return real(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", open_)


@pytest.mark.parametrize("writer", WRITERS)
def test_a_writer_writes_whole_files_and_leaves_no_temporary_one(writer: str, tmp_path: Path) -> None:
    name, write = WRITERS[writer]
    write(tmp_path / "out" / name)
    assert [p.name for p in (tmp_path / "out").iterdir()] == [name]
    assert (tmp_path / "out" / name).stat().st_size > 0


@pytest.mark.parametrize("writer", WRITERS)
@pytest.mark.parametrize(("fault", "reason"), [("ENOSPC", r"no space left on device \(\d+ MiB free\)"),
                                               ("EROFS", "read-only file system"), ("EACCES", "permission denied")])
def test_a_failed_write_is_one_line_and_keeps_the_previous_file(writer: str, fault: str, reason: str,
                                                                tmp_path: Path, monkeypatch) -> None:
    name, write = WRITERS[writer]
    target = tmp_path / name
    target.write_bytes(PREVIOUS)
    if fault == "ENOSPC":
        _fail_fsync(monkeypatch)
    else:
        _fail_open_under(monkeypatch, tmp_path, getattr(errno, fault))
    with pytest.raises(WriteError, match=f"^cannot write {target}: {reason}$") as caught:
        write(target)
    assert caught.value.status == 2
    monkeypatch.undo()
    assert target.read_bytes() == PREVIOUS
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_a_folder_that_is_a_file_is_named(tmp_path: Path) -> None:
    (tmp_path / "out").write_text("")
    with pytest.raises(WriteError, match=f"cannot write {tmp_path}/out/a/00.txt: {tmp_path}/out is a file"):
        write_trajectory(tmp_path / "out" / "a" / "00.txt", _trajectory(), "kitti")


def test_other_errors_of_the_body_pass_and_leave_nothing(tmp_path: Path) -> None:
    with pytest.raises(ZeroDivisionError), atomic.replacing(tmp_path / "a.txt") as tmp:
        tmp.write_text("partial")
        _ = 1 / 0
    assert list(tmp_path.iterdir()) == []


def test_a_write_removes_the_temporary_files_killed_writers_of_its_target_left(tmp_path: Path) -> None:
    """A writer killed with SIGKILL leaves its temporary file; the next write of the target removes it, but not
    those of a writer that still runs, of another host or of another target."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    host = socket.gethostname()
    left = {name: tmp_path / name for name in (
        f".00.tmp-{host}-{dead.pid}-0123abcd.txt",  # killed: removed
        f".00.tmp-{host}-{os.getpid()}-0123abcd.txt",  # running: kept
        f".00.tmp-elsewhere-{dead.pid}-0123abcd.txt",  # another host's: kept
        f".01.tmp-{host}-{dead.pid}-0123abcd.txt",  # another target's: kept
    )}
    for path in left.values():
        path.write_text("partial")
    write_trajectory(tmp_path / "00.txt", _trajectory(), "kitti")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["00.txt", *list(left)[1:]])


def test_a_wrapped_write_error_is_found_in_the_chain(tmp_path: Path) -> None:
    try:
        try:
            raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / "x.csv"))
        except OSError as inner:
            raise RuntimeError("writer failed") from inner
    except RuntimeError as outer:
        error = atomic.write_error(outer)
    assert str(error) == f"cannot write {tmp_path / 'x.csv'}: read-only file system"
    assert atomic.write_error(RuntimeError("other")) is None


def test_evaluate_json_into_a_read_only_folder_is_one_line(tmp_path: Path, monkeypatch, capsys) -> None:
    gt = tmp_path / "gt.txt"
    write_trajectory(gt, _trajectory(), "kitti")
    _fail_open_under(monkeypatch, tmp_path / "ro", errno.EROFS)
    assert main(["evaluate", "--gt", str(gt), "--est", str(gt), "--format", "kitti",
                 "--json", str(tmp_path / "ro" / "r.json")]) == 2
    err = capsys.readouterr().err
    assert err.splitlines()[-1] == f"dvo evaluate: error: cannot write {tmp_path}/ro/r.json: read-only file system"
    assert "Traceback" not in err and list((tmp_path / "ro").iterdir()) == []


def test_the_cli_boundary_names_a_library_write_on_one_line(tmp_path: Path, monkeypatch, capsys) -> None:
    """A write that no dvo writer made (Lightning's logs, a lock file) fails on a full disk: one line."""
    def run(args: object) -> int:
        try:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "metrics.csv"))
        except OSError as err:
            raise RuntimeError("a library's writer failed") from err

    monkeypatch.setattr("dvo.cli.evaluate.run", run)
    assert main(["evaluate", "--gt", "a", "--est", "b", "--format", "kitti"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dvo evaluate: error: cannot write {tmp_path}/metrics.csv: no space left on device (")
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize("writer", WRITERS)
def test_writers_on_a_real_full_disk(writer: str, full_disk: Path) -> None:
    name, write = WRITERS[writer]
    with pytest.raises(WriteError, match=f"^cannot write {full_disk}/out/{name}: no space left on device "
                                         r"\(0 MiB free\)$"):
        write(full_disk / "out" / name)
    assert list((full_disk / "out").iterdir()) == []


@pytest.mark.parametrize("writer", WRITERS)
def test_writers_on_a_real_read_only_disk(writer: str, read_only: Path) -> None:
    name, write = WRITERS[writer]
    with pytest.raises(WriteError, match=f"^cannot write {read_only}/out/{name}: read-only file system$"):
        write(read_only / "out" / name)
