"""The SLAM pose error the policy sees, per arm.

A SLAM-pose run's policy is fed the target's polar coordinates computed from the filter's
best pose (``SlamInTheLoop``), not the true one. Here every finished SLAM-pose run of a sweep
is driven again with its trained policy (noise off) towards the first ``targets`` of its
evaluation targets, SLAM in the loop exactly as in its evaluation (a fresh filter whose map
grows over the episodes, relocalised to the true pose at each episode's start, as at every
training reset), and at each policy call the filter's pose is compared with the true pose.
The error reported is what the policy saw: position error (m) and heading error (degrees),
mean, 95th percentile and maximum over every step of every episode.

``python -m slamnav.studies.pose_error measure ROOT PROFILE --out results/PROFILE`` needs the
runs' checkpoints (so it runs where the campaign ran, not on a clone) and adds the runs not yet
in ``OUT/pose_error.json``; ``... table OUT`` re-makes ``pose_error.md`` from that JSON alone.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

TARGETS = 20


def pose_error_run(run_dir, targets: int = TARGETS) -> dict:
    """Drive one run's policy to ``targets`` evaluation targets; the error statistics."""
    from slamnav.build import build
    from slamnav.config import load_config
    from slamnav.evaluate import evaluation_targets, load_agent, run_episode
    run_dir = Path(run_dir)
    cfg = load_config(run_dir / "config.toml")
    if cfg.pose_source != "slam":
        raise ValueError(f"{run_dir}: pose_source is {cfg.pose_source!r}, not 'slam'")
    setup = build(cfg, max_steps=cfg.evaluation.max_steps)
    agent = load_agent(run_dir, cfg, setup.agent)
    env, slam = setup.env, setup.slam
    pos, head = [], []

    def policy(obs):
        est, true = slam.pose, env.world.pose
        pos.append(float(np.hypot(*(est[:2] - true[:2]))))
        head.append(abs(math.degrees((est[2] - true[2] + math.pi) % (2 * math.pi) - math.pi)))
        return agent.act(obs, explore=False)
    outcomes = [run_episode(env, policy, t, seed=cfg.evaluation.seed if k == 0 else None)["outcome"]
                for k, t in enumerate(evaluation_targets(env, targets, cfg.evaluation.seed))]
    p, h = np.array(pos), np.array(head)
    return {"targets": targets, "steps": int(len(p)), "reached": outcomes.count("reached"),
            "pos_mean_m": float(p.mean()), "pos_p95_m": float(np.percentile(p, 95)), "pos_max_m": float(p.max()),
            "head_mean_deg": float(h.mean()), "head_p95_deg": float(np.percentile(h, 95)),
            "head_max_deg": float(h.max())}


def slam_runs(root, profile: str):
    """(experiment, arm, seed, run_dir) of every finished SLAM-pose run with a checkpoint."""
    from slamnav.experiments.definitions import EXPERIMENTS
    from slamnav.experiments.sweep import run_finished, sweep_dir
    for name, exp in EXPERIMENTS.items():
        for arm in exp.arms:
            if "pose_source=slam" not in arm.overrides:
                continue
            for d in sorted((sweep_dir(root, name, profile) / arm.name).glob("seed*")):
                if d.name[4:].isdigit() and run_finished(d, arm) and (d / "checkpoint").is_dir():
                    yield name, arm.name, int(d.name[4:]), d


def measure(root, profile: str, out, targets: int = TARGETS) -> list[dict]:
    """Add the runs of ``root`` not yet in ``out/pose_error.json``; rewrite the table."""
    from slamnav.atomic import write_text
    path = Path(out) / "pose_error.json"
    rows = json.loads(path.read_text()) if path.exists() else []
    have = {(r["experiment"], r["arm"], r["seed"]) for r in rows}
    for name, arm, seed, d in slam_runs(root, profile):
        if (name, arm, seed) in have:
            continue
        r = {"experiment": name, "arm": arm, "seed": seed} | pose_error_run(d, targets)
        rows = sorted([*rows, r], key=lambda q: (q["experiment"], q["arm"], q["seed"]))
        write_text(path, json.dumps(rows, indent=1) + "\n")        # after every run: a kill loses one
        print(f"{name}/{arm}/seed{seed}: position error mean {100 * r['pos_mean_m']:.1f} cm, "
              f"p95 {100 * r['pos_p95_m']:.1f} cm; heading mean {r['head_mean_deg']:.1f}°", flush=True)
    write_table(out)
    return rows


def table_markdown(rows: list[dict]) -> str:
    """One line per (experiment, arm): seeds, and the per-seed means' mean and range."""
    md = ["# The SLAM pose error the policy sees\n",
          f"Every finished SLAM-pose run driven again to the first {rows[0]['targets'] if rows else TARGETS} "
          "of its evaluation targets (noise off, SLAM in the loop as in its evaluation); at each policy "
          "call the filter's pose against the true pose. Made by `python -m slamnav.studies.pose_error` "
          "(its docstring says how). The true-pose arms see no error by construction.\n",
          "| experiment | arm | seeds | position error, mean (cm) | position error, p95 (cm) | "
          "position error, max (cm) | heading error, mean (°) | heading error, p95 (°) | targets reached |",
          "|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["experiment"], r["arm"]) for r in rows})
    for e, a in keys:
        rs = [r for r in rows if (r["experiment"], r["arm"]) == (e, a)]

        def span(k, scale=1.0):
            v = np.array([r[k] for r in rs]) * scale
            return f"{v.mean():.1f} ({v.min():.1f}–{v.max():.1f})" if len(v) > 1 else f"{v.mean():.1f}"
        reached = ", ".join(f"{r['reached']}/{r['targets']}" for r in rs)
        md.append(f"| {e} | {a} | {', '.join(str(r['seed']) for r in rs)} | {span('pos_mean_m', 100)} | "
                  f"{span('pos_p95_m', 100)} | {span('pos_max_m', 100)} | {span('head_mean_deg')} | "
                  f"{span('head_p95_deg')} | {reached} |")
    md.append("\nPer arm: the mean over seeds of each seed's statistic, with the seeds' range in brackets.")
    return "\n".join(md) + "\n"


def write_table(out) -> Path:
    from slamnav.atomic import write_text
    rows = json.loads((Path(out) / "pose_error.json").read_text())
    write_text(Path(out) / "pose_error.md", table_markdown(rows))
    return Path(out) / "pose_error.md"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m slamnav.studies.pose_error", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("measure", help="drive every finished SLAM-pose run of ROOT/PROFILE again")
    m.add_argument("root")
    m.add_argument("profile")
    m.add_argument("--out", required=True, help="where pose_error.json/.md go (e.g. results/medium)")
    m.add_argument("--targets", type=int, default=TARGETS)
    t = sub.add_parser("table", help="pose_error.md from OUT/pose_error.json")
    t.add_argument("out")
    args = p.parse_args(argv)
    try:
        if args.cmd == "measure":
            if args.targets < 1:
                raise ValueError(f"--targets must be at least 1, got {args.targets}")
            if not Path(args.root).is_dir():
                raise ValueError(f"{args.root}: no such directory")
            measure(args.root, args.profile, args.out, args.targets)
        else:
            if not (Path(args.out) / "pose_error.json").is_file():
                raise ValueError(f"{args.out}: no pose_error.json")
            write_table(args.out)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
