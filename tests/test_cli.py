"""CLI consistency: one output flag, --quiet on every long command, honest help, layouts' counts."""

from __future__ import annotations

import pytest

from slamnav.cli import build_parser, main


@pytest.mark.parametrize("cmd", ["sweep", "reproduce"])
@pytest.mark.parametrize("flag", ["--out", "--root"])
def test_sweep_output_flag_is_out_with_root_as_alias(cmd, flag):
    args = build_parser().parse_args([cmd, "exp1", flag, "/tmp/somewhere"])
    assert args.root == "/tmp/somewhere"


@pytest.mark.parametrize("argv", [
    ["train", "quick", "--out", "o"], ["evaluate", "r"],
    ["sweep", "exp1", "--out", "o"], ["reproduce", "all", "--out", "o"], ["sim2real", "r", "--out", "o"],
    ["figures", "r", "--out", "o"],
])
def test_every_long_command_takes_quiet(argv):
    args = build_parser().parse_args(argv + (["--quiet"] if argv[0] != "figures" else []))
    assert getattr(args, "quiet", None) is (True if argv[0] != "figures" else None)


def test_every_writing_command_takes_out():
    for argv in (["train", "quick"], ["sweep", "exp1"], ["reproduce", "exp1"], ["sim2real", "r"], ["figures", "r"]):
        assert hasattr(build_parser().parse_args(argv + ["--out", "o"]), "out" if argv[0] not in
                       ("sweep", "reproduce") else "root")


@pytest.mark.parametrize("cmd", ["sweep", "reproduce"])
def test_sweep_help_lists_all(cmd, capsys):
    with pytest.raises(SystemExit):
        main([cmd, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "exp1, exp2, exp3, exp4, sim2real" in text and "or all (sim2real last)" in text
    assert "--out ROOT, --root ROOT" in text


def test_unknown_experiment_exits_2(capsys):
    assert main(["sweep", "exp9", "--out", "nowhere"]) == 2
    assert "unknown experiment 'exp9'" in capsys.readouterr().err


def test_layouts_counts_walls_apart_from_boxes(capsys):
    assert main(["layouts", "tour", "env1"]) == 0
    tour, env1 = capsys.readouterr().out.splitlines()
    assert "boxes=1 walls=6 cylinders=1" in tour
    assert "boxes=3 walls=0" in env1
