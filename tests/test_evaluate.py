"""`dvo evaluate` through the real entry point, on the real trajectories: results, and refusals that
name the file and the problem (exit 2, nothing written)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest
import torch

from dvo.cli import main
from dvo.evaluation import AVERAGE_LABEL, POOLED_LABEL, evaluate_kitti
from dvo.metrics import AbsoluteTrajectoryError, AlignMode
from dvo.trajectory import read_kitti

ORB_00 = (0.6997337, 0.2533521, 3283)  # KITTI devkit values (see tests/test_metrics.py)


@pytest.fixture
def files(shared_data):
    folder = shared_data / "trajectories"
    return {
        "gt00": folder / "kitti_gt" / "00.txt",
        "orb00": folder / "estimates" / "KITTI_00_ORB.txt",
        "sptam00": folder / "estimates" / "KITTI_00_SPTAM.txt",
        "desk_gt": folder / "estimates" / "fr2_desk_groundtruth.txt",
        "desk_orb": folder / "estimates" / "fr2_desk_ORB.txt",
        "desk_mono": folder / "estimates" / "fr2_desk_ORB_kf_mono.txt",
    }


def test_kitti_file_with_json_and_plots(files, tmp_path, capsys):
    out, plots = tmp_path / "out.json", tmp_path / "plots"
    args = ["evaluate", "--gt", str(files["gt00"]), "--est", str(files["orb00"]), "--format", "kitti"]
    assert main([*args, "--json", str(out), "--plots", str(plots)]) == 0
    result = json.loads(out.read_text())
    assert {"t_rel", "r_rel", "n_segments", "ate", "per_length", "per_speed"} <= result.keys()
    assert (result["t_rel"], result["r_rel"]) == pytest.approx(ORB_00[:2], rel=2e-4)
    assert result["n_segments"] == ORB_00[2] and result["align"] == "none"
    assert [row["length"] for row in result["per_length"]] == [100.0 * k for k in range(1, 9)]
    assert all(row["n_segments"] >= 3 for row in result["per_speed"])
    for name in ("trajectory.png", "drift_vs_length.png", "drift_vs_speed.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "3283" in capsys.readouterr().out


@pytest.mark.parametrize(("align", "aligned"), [("none", "SE(3)-aligned"), ("sim3", "Sim(3)-aligned"),
                                               ("scale", "scaled, SE(3)-aligned")])
def test_the_file_form_names_its_sequence_and_the_plot_its_alignment(files, tmp_path, capsys, monkeypatch, align,
                                                                      aligned):
    """The Sequence column and the trajectory plot's title are the estimate's stem; its legend says how the
    plotted estimate is aligned."""
    from dvo import plots

    drawn, top_view = [], plots.top_view

    def recorded(gt, estimates, plane, title):
        drawn.append((title, [*estimates]))
        return top_view(gt, estimates, plane, title)

    monkeypatch.setattr(plots, "top_view", recorded)
    est = tmp_path / "02.txt"
    shutil.copy(files["orb00"], est)
    assert main(["evaluate", "--gt", str(files["gt00"]), "--est", str(est), "--format", "kitti", "--align", align,
                 "--plots", str(tmp_path / "plots")]) == 0
    table = capsys.readouterr().out.split("Per-frame motion")[0]
    assert any(line.split()[:1] == ["02"] for line in table.splitlines()), table
    assert drawn == [("02", [f"Estimate ({aligned})"])]


def test_kitti_directory_form_reports_sequences_average_and_pooled(files, tmp_path, capsys):
    gt_dir, est_dir = tmp_path / "gt", tmp_path / "est"
    gt_dir.mkdir()
    est_dir.mkdir()
    for name, est in (("00", "orb00"), ("99", "sptam00")):  # two sequences sharing 00's ground truth
        shutil.copy(files["gt00"], gt_dir / f"{name}.txt")
        shutil.copy(files[est], est_dir / f"{name}.txt")
    out = tmp_path / "out.json"
    args = ["evaluate", "--gt-dir", str(gt_dir), "--est-dir", str(est_dir), "--format", "kitti"]
    assert main([*args, "--sequences", "00", "99", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert AVERAGE_LABEL in printed and POOLED_LABEL["kitti"] in printed
    result = json.loads(out.read_text())
    seq = result["sequences"]
    assert seq["00"]["t_rel"] == pytest.approx(ORB_00[0], rel=2e-4)
    assert result["average"]["t_rel"] == pytest.approx((seq["00"]["t_rel"] + seq["99"]["t_rel"]) / 2)
    assert result["pooled"]["n_segments"] == 2 * ORB_00[2]


def test_tum_monocular_sim3_reports_scale(files, tmp_path):
    out = tmp_path / "out.json"
    args = ["evaluate", "--gt", str(files["desk_gt"]), "--est", str(files["desk_mono"]), "--format", "tum"]
    with pytest.warns(UserWarning, match="repeated timestamp"):
        assert main([*args, "--align", "sim3", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert {"ate", "rpe_trans", "rpe_rot", "n_pairs", "scale"} <= result.keys()
    assert result["ate"] == pytest.approx(0.00789978, rel=2e-4)
    assert result["scale"] == pytest.approx(2.2283438, rel=2e-4)


def test_kitti_line_counts_must_agree(files, tmp_path, capsys):
    short = tmp_path / "short.txt"
    short.write_text("".join(files["orb00"].read_text().splitlines(keepends=True)[:100]))
    assert main(["evaluate", "--gt", str(files["gt00"]), "--est", str(short), "--format", "kitti"]) == 2
    err = capsys.readouterr().err
    assert str(files["gt00"]) in err and str(short) in err and "4541" in err and "100" in err


def test_library_scale_alignment_changes_only_t_rel(files):
    gt, est = read_kitti(files["gt00"]), read_kitti(files["orb00"])
    plain, scaled = evaluate_kitti(gt, est), evaluate_kitti(gt, est, "scale")
    assert scaled["r_rel"] == pytest.approx(plain["r_rel"], rel=1e-12)
    assert scaled["t_rel"] != pytest.approx(plain["t_rel"], rel=1e-3) and "scale" in scaled
    assert evaluate_kitti(gt, est, "se3")["t_rel"] == pytest.approx(plain["t_rel"], rel=1e-9)


def test_kitti_json_has_the_motion_diagnostics_of_a_real_estimate(files, tmp_path):
    """ORB-SLAM2 on KITTI 00 follows the per-frame motion; a constant-speed straight estimate does not."""
    out = tmp_path / "orb.json"
    assert main(["evaluate", "--gt", str(files["gt00"]), "--est", str(files["orb00"]), "--format", "kitti",
                 "--json", str(out)]) == 0
    orb = json.loads(out.read_text())
    assert orb["speed_corr"] > 0.9 and orb["yaw_corr"] > 0.9
    gt = read_kitti(files["gt00"])
    from dvo.geometry import integrate
    from dvo.trajectory import Trajectory, write_kitti

    step = torch.eye(4, dtype=torch.float64)
    step[2, 3] = 1.0
    constant = tmp_path / "constant.txt"
    write_kitti(constant, Trajectory(integrate(step.expand(1, len(gt) - 1, 4, 4))[0]))
    assert main(["evaluate", "--gt", str(files["gt00"]), "--est", str(constant), "--format", "kitti",
                 "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["speed_corr"] is None and result["yaw_corr"] is None  # not measurable: nothing varies


def test_outputs_that_would_overwrite_an_input_or_cannot_be_written_are_refused(files, tmp_path, capsys):
    est = tmp_path / "est.txt"
    shutil.copy(files["orb00"], est)
    before = est.read_bytes()
    base = ["evaluate", "--gt", str(files["gt00"]), "--est", str(est), "--format", "kitti"]
    assert main([*base, "--json", str(est)]) == 2
    assert "--json is one of the input trajectories" in capsys.readouterr().err
    assert est.read_bytes() == before
    assert main([*base, "--json", str(tmp_path)]) == 2
    assert "--json is a folder" in capsys.readouterr().err
    assert main([*base, "--plots", str(est)]) == 2
    assert "--plots is a file" in capsys.readouterr().err
    assert est.read_bytes() == before


@pytest.mark.parametrize("option", [["--delta", "0"], ["--delta", "-1"], ["--max-dt", "-1"]])
def test_meaningless_tum_options_are_refused(files, option, capsys):
    args = ["evaluate", "--gt", str(files["desk_gt"]), "--est", str(files["desk_mono"]), "--format", "tum", *option]
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    assert exit_info.value.code == 2
    assert option[0] in capsys.readouterr().err


# ----------------------------------------------------------------------------- refusals and reasons
def _refused(args: list[str], out, capsys) -> str:
    """The one-line error of `dvo evaluate` with `args`, which must exit 2 without writing `out`."""
    assert main(["evaluate", *args, "--json", str(out)]) == 2
    captured = capsys.readouterr()
    assert not out.exists() and captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dvo evaluate: error: ")
    return lines[0]


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "binary"])
@pytest.mark.parametrize("which", ["gt", "est"])
def test_files_that_are_not_text_are_refused_naming_the_file(files, tmp_path, capsys, encoding, which):
    bad = tmp_path / "bad.txt"
    text = files["orb00"].read_text()
    bad.write_bytes(files["orb00"].read_bytes()[:4096].replace(b"\n", b"\0") if encoding == "binary"
                    else text.encode(encoding))
    paths = {"gt": files["gt00"], "est": files["orb00"], which: bad}
    error = _refused(["--gt", str(paths["gt"]), "--est", str(paths["est"]), "--format", "kitti"],
                     tmp_path / "out.json", capsys)
    assert f"{bad}: not a text trajectory file" in error


def _still_copy(source, path, fmt: str) -> None:
    """`source` with every position replaced by the first one: an estimate that does not move."""
    rows = [line.split() for line in source.read_text().splitlines() if line and not line.startswith("#")]
    columns = (3, 7, 11) if fmt == "kitti" else (1, 2, 3)
    path.write_text("".join(" ".join(rows[0][c] if c in columns else v for c, v in enumerate(r)) + "\n" for r in rows))


@pytest.mark.parametrize("fmt", ["kitti", "tum"])
def test_a_still_estimate_cannot_be_aligned_with_a_scale(files, tmp_path, capsys, fmt):
    gt, est = (files["gt00"], files["orb00"]) if fmt == "kitti" else (files["desk_gt"], files["desk_orb"])
    still = tmp_path / "still.txt"
    _still_copy(est, still, fmt)
    args = ["--gt", str(gt), "--est", str(still), "--format", fmt, "--align", "sim3"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the real fr2/desk ground truth repeats one stamp
        error = _refused(args, tmp_path / "out.json", capsys)
    assert f"{still}: cannot align the estimate (sim3): the estimate does not move" in error


def test_an_estimate_of_two_poses_cannot_be_aligned(files, tmp_path, capsys):
    gt, est = tmp_path / "gt.txt", tmp_path / "est.txt"
    gt.write_text("".join(files["gt00"].read_text().splitlines(keepends=True)[:2]))
    est.write_text("".join(files["orb00"].read_text().splitlines(keepends=True)[:2]))
    error = _refused(["--gt", str(gt), "--est", str(est), "--format", "kitti"], tmp_path / "out.json", capsys)
    assert f"{est}: cannot align the estimate (se3): se3 alignment needs at least 3 positions, got 2" in error


def test_a_path_under_100_m_says_why_it_has_no_drift(shared_data, files, tmp_path, capsys):
    """The real 51 poses of KITTI 06 (60 m) alone, and beside the whole of 00 in the directory form."""
    short = shared_data / "kitti" / "dataset" / "poses" / "06.txt"
    positions = read_kitti(short).positions.numpy()
    length = float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
    reason = f"t_rel/r_rel need a ground-truth path longer than 100 m; this one is {length:.1f} m"
    alone = tmp_path / "alone.json"
    assert main(["evaluate", "--gt", str(short), "--est", str(short), "--format", "kitti", "--json", str(alone)]) == 0
    assert f"note: {reason}" in capsys.readouterr().out
    assert json.loads(alone.read_text())["t_rel"] is None and json.loads(alone.read_text())["drift_reason"] == reason
    gt_dir, est_dir = tmp_path / "gt", tmp_path / "est"
    for folder in (gt_dir, est_dir):
        folder.mkdir()
        shutil.copy(short, folder / "06.txt")
    shutil.copy(files["gt00"], gt_dir / "00.txt")
    shutil.copy(files["orb00"], est_dir / "00.txt")
    out = tmp_path / "out.json"
    assert main(["evaluate", "--gt-dir", str(gt_dir), "--est-dir", str(est_dir), "--format", "kitti",
                 "--json", str(out)]) == 0
    assert f"note: 06: {reason}" in capsys.readouterr().out
    result = json.loads(out.read_text())
    short_result = result["sequences"]["06"]
    assert short_result["t_rel"] is None and short_result["r_rel"] is None and short_result["n_segments"] == 0
    assert short_result["drift_reason"] == reason and "drift_reason" not in result["sequences"]["00"]
    assert result["average"]["t_rel"] is None and "06" in result["average"]["drift_reason"]
    assert result["pooled"]["t_rel"] == pytest.approx(ORB_00[0], rel=2e-4) and "drift_reason" not in result["pooled"]


def test_ate_is_se3_aligned_as_in_training(files, tmp_path, capsys):
    """`ate` of `dvo evaluate` on KITTI (no alignment for drift) is training's `test/ate` (SE(3)-aligned)."""
    out = tmp_path / "out.json"
    assert main(["evaluate", "--gt", str(files["gt00"]), "--est", str(files["orb00"]), "--format", "kitti",
                 "--json", str(out)]) == 0
    assert "ATE after SE(3) alignment" in capsys.readouterr().out
    result = json.loads(out.read_text())
    assert (result["align"], result["ate_alignment"]) == ("none", "se3")
    training = AbsoluteTrajectoryError(align=AlignMode.SE3)
    training.update(read_kitti(files["orb00"]).poses, read_kitti(files["gt00"]).poses, sequence="00")
    assert result["ate"] == pytest.approx(training.compute()["ate"], rel=1e-12)


def test_evaluate_imports_neither_torch_nor_matplotlib(files):
    args = ["evaluate", "--gt", str(files["gt00"]), "--est", str(files["orb00"]), "--format", "kitti"]
    code = (f"import sys; from dvo.cli import main; main({args!r}); "
            "print(*(m in sys.modules for m in ('torch', 'matplotlib', 'rich')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.splitlines()[-1] == "False False False"
