"""`dvo demo`'s synthetic table and demo.json entries: the KITTI devkit's drift for a KITTI-layout chain, RPE for a
TUM-layout one (rooms are shorter than the devkit's 100 m segments, so their drift is null), the learning
diagnostics for both."""

from dvo.cli.demo import _table, summary
from dvo.console import console


def test_a_kitti_chain_reports_drift_per_sequence_and_avg():
    test = {"test/t_rel_avg": 7.0, "test/r_rel_avg": 3.0, "test/speed_corr": 0.9, "test/yaw_corr": 0.98,
            "test/t_rel/40": 6.0, "test/r_rel/40": 2.0, "test/speed_corr/40": 0.8, "test/yaw_corr/40": float("nan"),
            "test/rpe_trans": 0.5}
    entry = summary(test)
    assert entry == {"Avg": {"t_rel": 7.0, "r_rel": 3.0, "speed_corr": 0.9, "yaw_corr": 0.98},
                     "40": {"t_rel": 6.0, "r_rel": 2.0, "speed_corr": 0.8, "yaw_corr": None}}


def test_a_tum_chain_reports_rpe_in_place_of_the_drift(capsys):
    test = {"test/rpe_trans": 0.2, "test/rpe_rot": 13.5, "test/speed_corr": 0.2, "test/yaw_corr": 0.97,
            "test/rpe_trans/synth_40": 0.16, "test/rpe_rot/synth_40": 13.3, "test/speed_corr/synth_40": 0.4,
            "test/yaw_corr/synth_40": 0.96}
    entry = summary(test)
    assert entry["Avg"] == {"rpe_trans": 0.2, "rpe_rot": 13.5, "speed_corr": 0.2, "yaw_corr": 0.97}
    assert entry["synth_40"]["rpe_rot"] == 13.3
    console().print(_table(entry, entry))
    printed = capsys.readouterr().out
    assert "RPE deg/s" in printed and "t_rel" not in printed and "13.50 -> 13.50" in printed
