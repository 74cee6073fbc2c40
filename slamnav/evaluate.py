"""The evaluation protocol (thesis §7.2.2.1, §7.3, Fig. 7.13).

* **Fixed random targets** — ``evaluation.targets`` (100) targets drawn from
  ``evaluation.seed`` uniformly over the free space reachable from the layout's start pose, the
  same list for every policy evaluated on that layout; each episode starts at the start pose,
  lasts at most ``evaluation.max_steps`` (400) steps, exploration noise off. Reported: success
  ratio, the number of actions to reach a target (mean ± std over the reached ones, Table 7.4),
  path length, and every trajectory.
* **Waypoint tour** — the targets of a layout's ``waypoints`` list in order, each leg starting
  where the last one ended (the robot is not sent back to the start): completed or where it
  failed, and the distance travelled (Fig. 7.13).
* **Transfer** — either of the above on another layout than the training one (§7.3).

When the run's policy localises with SLAM, evaluation runs a fresh filter that maps the
evaluation arena as it goes (kept across the targets), since a transferred policy meets an
arena its training map never saw.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from slamnav.atomic import atomic_path
from slamnav.atomic import write_text as write_atomic
from slamnav.build import build
from slamnav.config import ConfigError, load_config
from slamnav.sim.env import NavEnv
from slamnav.checkpoints import load_latest


def evaluation_targets(env: NavEnv, n: int, seed: int) -> list[tuple[float, float]]:
    """``n`` targets uniform over the free space reachable from the layout's start pose, at
    least ``min_target_distance`` from it; the same list for the same layout, n and seed."""
    rng = np.random.default_rng(seed)
    start = env.layout.start_poses[0]
    comp = env.free_space.component(*start[:2])
    return [env.free_space.sample(rng, comp, avoid=start, min_distance=env.config.min_target_distance)
            for _ in range(n)]


def run_episode(env: NavEnv, policy, target, start_pose=None, seed: int | None = None) -> dict:
    """One noise-free episode towards ``target`` from ``start_pose`` (default: the layout's
    start pose, even for a policy trained from random starts); ``policy(obs) -> action``."""
    start = env.layout.start_poses[0] if start_pose is None else start_pose   # never a random start
    opts = {"target": tuple(target), "start_pose": tuple(start)}
    obs, info = env.reset(seed=seed, options=opts)
    traj = [info["pose"][:2].copy()]
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        traj.append(info["pose"][:2].copy())
        if term or trunc:
            break
    traj = np.array(traj)
    outcome = "reached" if info["reached"] else "crashed" if info["crashed"] else "timeout"
    return {"target": [float(target[0]), float(target[1])], "outcome": outcome, "actions": int(info["steps"]),
            "path_length": float(np.linalg.norm(np.diff(traj, axis=0), axis=1).sum()),
            "trajectory": traj, "final_pose": info["pose"]}


def summarize(episodes: list[dict]) -> dict:
    reached = [e for e in episodes if e["outcome"] == "reached"]
    acts = np.array([e["actions"] for e in reached], dtype=float)
    paths = np.array([e["path_length"] for e in reached], dtype=float)
    return {"n_targets": len(episodes), "success_ratio": len(reached) / max(len(episodes), 1),
            "reached": len(reached), "crashed": sum(e["outcome"] == "crashed" for e in episodes),
            "timeout": sum(e["outcome"] == "timeout" for e in episodes),
            "actions_mean": float(acts.mean()) if len(acts) else math.nan,
            "actions_std": float(acts.std()) if len(acts) else math.nan,
            "path_length_mean": float(paths.mean()) if len(paths) else math.nan,
            "path_length_std": float(paths.std()) if len(paths) else math.nan}


def evaluate_policy(env: NavEnv, policy, targets, seed: int = 0, report=None) -> tuple[dict, list[dict]]:
    """Every target from the layout's start pose; returns (summary, per-target episodes).
    ``report``: a :class:`slamnav.progress.Reporter` told about each target."""
    episodes = []
    for k, t in enumerate(targets):
        episodes.append(run_episode(env, policy, t, seed=seed if k == 0 else None))
        if report is not None:
            done = sum(e["outcome"] == "reached" for e in episodes)
            report.tick(f"target {k + 1}/{len(targets)}, {done} reached")
    return summarize(episodes), episodes


def waypoint_tour(env: NavEnv, policy, waypoints=None, seed: int = 0) -> dict:
    """Visit ``waypoints`` (default: the layout's) in order, each leg from where the last ended."""
    waypoints = list(env.layout.waypoints if waypoints is None else waypoints)
    if not waypoints:
        raise ValueError(f"layout {env.layout.name!r} has no waypoints for a tour")
    pose, legs = None, []
    for k, wp in enumerate(waypoints):
        leg = run_episode(env, policy, wp, start_pose=pose, seed=seed if k == 0 else None)
        legs.append(leg)
        if leg["outcome"] != "reached":
            break
        pose = leg["final_pose"]
    done = len(legs) == len(waypoints) and legs[-1]["outcome"] == "reached"
    return {"completed": done, "waypoints": len(waypoints),
            "reached": sum(l["outcome"] == "reached" for l in legs),
            "failed_at": None if done else len(legs),       # 1-based number of the waypoint missed
            "failure": None if done else legs[-1]["outcome"],
            "distance": float(sum(l["path_length"] for l in legs)),
            "actions": int(sum(l["actions"] for l in legs)),
            "trajectory": np.vstack([l["trajectory"] for l in legs])}


def save_trajectories(path: Path, episodes: list[dict]) -> None:
    """All trajectories in one .npz: ``points`` (concatenated x, y), ``offsets`` (start of each),
    ``targets`` and ``outcomes`` — no pickled objects."""
    pts = np.vstack([e["trajectory"] for e in episodes])
    offsets = np.cumsum([0] + [len(e["trajectory"]) for e in episodes])
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, points=pts, offsets=offsets,
                            targets=np.array([e["target"] for e in episodes]),
                            outcomes=np.array([e["outcome"] for e in episodes]))


def load_trajectories(path: Path) -> list[dict]:
    d = np.load(path)
    o = d["offsets"]
    return [{"trajectory": d["points"][o[k]:o[k + 1]], "target": d["targets"][k], "outcome": str(d["outcomes"][k])}
            for k in range(len(o) - 1)]


def load_agent(run_dir: Path, cfg, setup_agent):
    """``setup_agent`` with the run's newest readable checkpoint (see :func:`slamnav.train.load_latest`)."""
    setup_agent.load_state_dict(load_latest(run_dir, warn=lambda m: print(m, file=sys.stderr))["agent"])
    return setup_agent


def json_clean(x):
    """``x`` with NaN and infinities (e.g. the mean actions when nothing was reached) as ``None``
    (``null`` in JSON), through dicts, lists and tuples."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_clean(v) for v in x]
    return x


def json_text(obj) -> str:
    """``obj`` as strict JSON (:func:`json_clean` first)."""
    return json.dumps(json_clean(obj), indent=1, allow_nan=False) + "\n"


def evaluate_run(run_dir: str | Path, layout: str | None = None, n_targets: int | None = None,
                 tour: bool = False, report=None) -> dict:
    """Evaluate a trained run directory; writes ``evaluation[_LAYOUT].json`` and the
    trajectories beside it (``tour[_LAYOUT].json`` with ``tour=True``). When ``n_targets``
    differs from the config's ``evaluation.targets`` the files go to ``RUN_DIR/targetsN/``
    instead, so an evaluation with other settings never replaces the default one. Returns the summary; a bad ``n_targets`` raises
    :class:`~slamnav.config.ConfigError` before anything is read or written."""
    if n_targets is not None and (not isinstance(n_targets, int) or isinstance(n_targets, bool) or n_targets < 1):
        raise ConfigError(f"--targets must be a positive number of targets, got {n_targets!r}")
    run_dir = Path(run_dir)
    if not (run_dir / "config.toml").exists():
        raise FileNotFoundError(f"{run_dir} is not a run directory (no config.toml)")
    cfg = load_config(run_dir / "config.toml")
    train_layout = cfg.env.layout
    layout = layout or ("tour" if tour else train_layout)
    setup = build(cfg, layout=layout, max_steps=cfg.evaluation.max_steps)
    agent = load_agent(run_dir, cfg, setup.agent)
    policy = lambda obs: agent.act(obs, explore=False)        # noqa: E731
    home = "tour" if tour else train_layout          # files for the default layout carry no suffix
    suffix = "" if layout == home else f"_{Path(layout).stem}"
    if tour:
        res = waypoint_tour(setup.env, policy, seed=cfg.evaluation.seed)
        with atomic_path(run_dir / f"tour{suffix}_trajectory.npy", suffix=".npy") as tmp:
            np.save(tmp, res["trajectory"])
        out = {k: v for k, v in res.items() if k != "trajectory"} | {"layout": layout}
        write_atomic(run_dir / f"tour{suffix}.json", json_text(out))
        return out
    n = cfg.evaluation.targets if n_targets is None else n_targets
    where = run_dir if n == cfg.evaluation.targets else run_dir / f"targets{n}"
    targets = evaluation_targets(setup.env, n, cfg.evaluation.seed)
    summary, episodes = evaluate_policy(setup.env, policy, targets, seed=cfg.evaluation.seed, report=report)
    summary |= {"layout": layout, "max_steps": cfg.evaluation.max_steps, "targets_seed": cfg.evaluation.seed,
                "per_target": [{k: e[k] for k in ("target", "outcome", "actions", "path_length")} for e in episodes]}
    summary["file"] = str(where / f"evaluation{suffix}.json")
    write_atomic(where / f"evaluation{suffix}.json", json_text(summary))
    save_trajectories(where / f"evaluation{suffix}_trajectories.npz", episodes)
    return summary
