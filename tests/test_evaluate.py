"""`dvo evaluate` through the real entry point, on the real trajectories."""

from __future__ import annotations

import json
import shutil

import pytest
import torch

from dvo.cli import main
from dvo.evaluate import AVERAGE_LABEL, POOLED_LABEL, evaluate_kitti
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
