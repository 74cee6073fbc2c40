"""Direct transfer (thesis §7.5, Fig. 7.16): one policy, both simulators, the same targets.

A policy is run without exploration noise from the layout's start pose to each target, once in
the training simulator and once on the "real" (reality-gap) robot, giving *paired
trajectories*. How far apart a pair is — the **trajectory mismatch** — is the symmetric mean
distance between the two paths,

    D(P, Q) = ½ [ mean_{p ∈ P} dist(p, Q) + mean_{q ∈ Q} dist(q, P) ],

where dist(p, Q) is the distance from point p to the polyline Q (its nearest segment, not just
its nearest vertex). D is 0 for identical paths and equals h for two parallel straight paths a
distance h apart; it compares where the robots drove, not when, so a real robot that follows
the simulated path more slowly is not penalised for it. The mismatch of a policy is the mean
of D over the targets (Algorithm 9's measure after each iteration, Fig. 7.18).
"""

from __future__ import annotations

import numpy as np

from slamnav.atomic import atomic_path
from slamnav.evaluate import run_episode, summarize


def point_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` (N, 2) to the polyline through ``polyline`` (M, 2)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    if len(q) == 1:
        return np.linalg.norm(p - q[0], axis=1)
    a, b = q[:-1], q[1:]                                   # segments a → b
    ab = b - a
    len2 = np.einsum("ij,ij->i", ab, ab)
    ap = p[:, None, :] - a[None, :, :]                     # (N, M-1, 2)
    t = np.where(len2 > 0, np.einsum("nmj,mj->nm", ap, ab) / np.where(len2 > 0, len2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None, :] - nearest, axis=2).min(axis=1)


def trajectory_distance(p: np.ndarray, q: np.ndarray) -> float:
    """D(P, Q) of the module docstring (metres)."""
    return 0.5 * float(point_to_polyline(p, q).mean() + point_to_polyline(q, p).mean())


def mismatch(sim_episodes: list[dict], real_episodes: list[dict]) -> float:
    """Mean D over paired episodes (same targets, same order)."""
    if len(sim_episodes) != len(real_episodes) or not sim_episodes:
        raise ValueError("mismatch needs the same, non-zero number of simulated and real episodes")
    for s, r in zip(sim_episodes, real_episodes):
        if not np.allclose(s["target"], r["target"]):
            raise ValueError(f"episodes are not paired: targets {s['target']} and {r['target']}")
    return float(np.mean([trajectory_distance(s["trajectory"], r["trajectory"])
                          for s, r in zip(sim_episodes, real_episodes)]))


def rollouts(env, policy, targets, seed: int = 0, report=None, label: str = "") -> list[dict]:
    """One noise-free episode per target from the start pose (the first reset seeded);
    ``report`` (a :class:`slamnav.progress.Reporter`) is told about each target."""
    out = []
    for k, t in enumerate(targets):
        out.append(run_episode(env, policy, t, seed=seed if k == 0 else None))
        if report is not None:
            report.tick(f"{label} target {k + 1}/{len(targets)}")
    return out


def direct_transfer(sim_env, real_env, policy, targets, seed: int = 0, report=None) -> dict:
    """Run ``policy`` in both simulators on ``targets``: success summaries, the paired episodes
    and their mismatch."""
    sim_eps = rollouts(sim_env, policy, targets, seed, report, "sim")
    real_eps = rollouts(real_env, policy, targets, seed, report, "real")
    return {"sim": summarize(sim_eps), "real": summarize(real_eps), "mismatch": mismatch(sim_eps, real_eps),
            "sim_episodes": sim_eps, "real_episodes": real_eps}


def save_paired(path, sim_episodes: list[dict], real_episodes: list[dict], reference: list[dict] | None = None) -> None:
    """Paired trajectories in one .npz (no pickled objects): for ``sim``, ``real`` (and the
    optional ``reference`` set) the concatenated points ``{k}_points``, the start of each episode
    ``{k}_offsets`` and ``{k}_outcomes``; ``targets`` once."""
    arrays = {"targets": np.array([e["target"] for e in sim_episodes], dtype=np.float64)}
    sets = {"sim": sim_episodes, "real": real_episodes}
    if reference is not None:
        sets["reference"] = reference
    for k, eps in sets.items():
        arrays[f"{k}_points"] = np.vstack([e["trajectory"] for e in eps])
        arrays[f"{k}_offsets"] = np.cumsum([0] + [len(e["trajectory"]) for e in eps])
        arrays[f"{k}_outcomes"] = np.array([e["outcome"] for e in eps])
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def load_paired(path) -> dict:
    """``{"targets": (K, 2), "sim": [traj, …], "real": [traj, …], ("reference": …),
    "sim_outcomes": […], …}`` from :func:`save_paired`."""
    d = np.load(path)
    out = {"targets": d["targets"]}
    for k in ("sim", "real", "reference"):
        if f"{k}_points" in d:
            o = d[f"{k}_offsets"]
            out[k] = [d[f"{k}_points"][o[i]:o[i + 1]] for i in range(len(o) - 1)]
            out[f"{k}_outcomes"] = [str(x) for x in d[f"{k}_outcomes"]]
    return out
