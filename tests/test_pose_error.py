"""The SLAM pose error the policy sees: measured on a trained SLAM-pose run, and the
published table regenerated from its JSON."""

import json
from pathlib import Path

import pytest

from slamnav.studies import pose_error as PE

RESULTS = Path(__file__).resolve().parents[1] / "results"


def test_measure_drives_every_slam_run_once_and_the_table_follows(tmp_path, capsys):
    from slamnav.experiments.sweep import sweep
    sweep("exp1", "tiny", [0], root=tmp_path / "runs")                # standard (true pose) + combined (SLAM)
    rows = PE.measure(tmp_path / "runs", "tiny", tmp_path / "out", targets=2)
    assert [(r["experiment"], r["arm"], r["seed"]) for r in rows] == [("exp1", "combined", 0)]   # SLAM arms only
    r = rows[0]
    assert r["steps"] > 0 and 0 <= r["pos_mean_m"] <= r["pos_p95_m"] <= r["pos_max_m"] < 1.0
    assert 0 <= r["head_mean_deg"] <= r["head_max_deg"] <= 180
    md = (tmp_path / "out" / "pose_error.md").read_text()
    assert "| exp1 | combined | 0 |" in md and f"{100 * r['pos_mean_m']:.1f}" in md
    again = PE.measure(tmp_path / "runs", "tiny", tmp_path / "out", targets=2)      # nothing new: not re-run
    assert again == rows and "exp1/combined/seed0" not in capsys.readouterr().out.split("seed0:")[-1]
    with pytest.raises(ValueError, match="pose_source"):
        PE.pose_error_run(tmp_path / "runs" / "tiny" / "exp1" / "standard" / "seed0")


def test_cli_names_bad_input(tmp_path, capsys):
    assert PE.main(["measure", str(tmp_path / "nope"), "medium", "--out", str(tmp_path)]) == 2
    assert "nope: no such directory" in capsys.readouterr().err
    assert PE.main(["table", str(tmp_path)]) == 2


@pytest.mark.parametrize("profile", sorted(p.parent.name for p in RESULTS.glob("*/pose_error.json")))
def test_published_pose_error_table_regenerates(tmp_path, profile):
    (tmp_path / "pose_error.json").write_text((RESULTS / profile / "pose_error.json").read_text())
    PE.write_table(tmp_path)
    assert (tmp_path / "pose_error.md").read_text() == (RESULTS / profile / "pose_error.md").read_text()
    assert all(r["steps"] > 0 for r in json.loads((tmp_path / "pose_error.json").read_text()))
