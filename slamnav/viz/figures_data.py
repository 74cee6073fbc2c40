"""Reading run and sweep directories for the figures, and the statistics the figures draw.

The files (written by :mod:`slamnav.train`, :mod:`slamnav.evaluate`,
:mod:`slamnav.experiments.analysis` and the sim-to-real module)::

    RUN_DIR/config.toml                       the resolved config (layout, reward, seed)
    RUN_DIR/episodes.csv                      episode, steps, total_steps, outcome, return, collisions, wall_time
    RUN_DIR/q_values.csv                      total_steps, mean_q
    RUN_DIR/success_ratio.csv                 episode, success_ratio
    RUN_DIR/evaluation[_LAYOUT].json          success_ratio, ..., layout,
                                              per_target[{target, outcome, actions, path_length}]
    RUN_DIR/evaluation[_LAYOUT]_trajectories.npz
    RUN_DIR/tour[_LAYOUT].json, tour[_LAYOUT]_trajectory.npy
    RUN_DIR/checkpoint/state.pt or slam_map.npz  the last SLAM map (a published run has the .npz only)
    RUN_DIR/sim2real/losses.csv               iteration, epoch, train_loss, val_loss
    RUN_DIR/sim2real/iterations.csv           iteration, mismatch [, mismatch_reference]
                                              [, success_ratio | real_success, sim_success]
    RUN_DIR/sim2real/trajectories_iterK.npz   per iteration K: sim_*, real_*, reference_* points,
                                              offsets, outcomes; targets (slamnav.sim2real)
    RUN_DIR/sim2real/metrics.json             its "layout"
    RUN_DIR/sim2real/trajectories.npz         or, one file: real_points, real_offsets, sim_points,
                                              sim_offsets, targets [, iteration (one per pair), layout]
    SWEEP_DIR/summary.json                    one metrics dict per run, with "arm" and "seed"
    SWEEP_DIR/ARM/seedK/                      the run directories

A file that is absent raises :class:`MissingData` (the figure is skipped, with the reason); a
file that is present but malformed raises :class:`FigureDataError`, naming the file and what
is wrong with it.

Statistics over seeds (every band and error bar of the figures): the mean over the n seeds
and the 95 % Student-t interval of that mean, ``mean ± t_{0.975, n−1} · s / √n`` with ``s`` the
sample standard deviation; with one seed the interval collapses onto the mean. (The tables
of :mod:`slamnav.experiments.analysis` report IQMs with bootstrap intervals; with the handful
of seeds a figure shows, the mean and its t-interval are the readable summary of a curve.)
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np


class MissingData(Exception):
    """The data a figure needs is not there (the figure is skipped, with this reason)."""


class FigureDataError(ValueError):
    """A data file is present but malformed; the message names the file."""


# --- files ------------------------------------------------------------------------------------


def read_csv(path, columns: dict, optional: dict | None = None) -> dict:
    """Columns of a CSV file as arrays: ``columns`` maps a column name to ``float``, ``int`` or
    ``str``; ``optional`` columns are read when the file has them. Raises MissingData if the
    file is absent, FigureDataError if a column is missing or a value does not parse."""
    path = Path(path)
    if not path.exists():
        raise MissingData(f"no {path.name} in {path.parent}")
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in columns if c not in (reader.fieldnames or [])]
            if missing:
                raise FigureDataError(f"{path}: missing column(s) {missing}; found {reader.fieldnames}")
            rows = list(reader)
            columns = columns | {k: v for k, v in (optional or {}).items() if k in reader.fieldnames}
        out = {}
        for name, kind in columns.items():
            values = [r[name] for r in rows]
            out[name] = np.array(values, dtype=str) if kind is str else np.array([kind(float(v)) for v in values])
        return out
    except (ValueError, TypeError) as e:
        if isinstance(e, FigureDataError):
            raise
        raise FigureDataError(f"{path}: {e}") from None


def read_json(path):
    path = Path(path)
    if not path.exists():
        raise MissingData(f"no {path.name} in {path.parent}")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise FigureDataError(f"{path}: not valid JSON ({e})") from None


def read_episodes(run_dir) -> dict:
    return read_csv(Path(run_dir) / "episodes.csv", {
        "episode": int, "steps": int, "total_steps": int, "outcome": str, "return": float, "collisions": int})


def read_q(run_dir) -> dict:
    return read_csv(Path(run_dir) / "q_values.csv", {"total_steps": int, "mean_q": float})


def read_success(run_dir) -> dict:
    return read_csv(Path(run_dir) / "success_ratio.csv", {"episode": int, "success_ratio": float})


def read_config(run_dir):
    """The run's TrainConfig (FigureDataError if config.toml does not load)."""
    from slamnav.config import ConfigError, load_config
    path = Path(run_dir) / "config.toml"
    if not path.exists():
        raise MissingData(f"no config.toml in {run_dir}")
    try:
        return load_config(path)
    except (ConfigError, ValueError) as e:
        raise FigureDataError(f"{path}: {e}") from None


def training_layout(run_dir) -> str:
    return str(read_config(run_dir).env.layout)


def evaluation_suffix(run_dir, layout: str | None) -> str:
    """``""`` for the run's training layout (or None), else ``"_LAYOUT"`` (the transfer files)."""
    if layout is None or layout == training_layout(run_dir):
        return ""
    return f"_{Path(layout).stem}"


def read_evaluation(run_dir, layout: str | None = None) -> dict:
    """The evaluation summary with ``targets`` (n, 2) and ``outcomes`` (n,) arrays added."""
    path = Path(run_dir) / f"evaluation{evaluation_suffix(run_dir, layout)}.json"
    ev = read_json(path)
    try:
        per = ev["per_target"]
        ev["targets"] = np.array([p["target"] for p in per], float).reshape(-1, 2)
        ev["outcomes"] = np.array([p["outcome"] for p in per], dtype=str)
        ev["path_lengths"] = np.array([p.get("path_length", math.nan) for p in per], float)
        ev["layout"] = ev.get("layout") or layout or training_layout(run_dir)
    except (KeyError, TypeError, ValueError) as e:
        raise FigureDataError(f"{path}: per_target entries need target and outcome ({e!r})") from None
    return ev


def read_evaluation_trajectories(run_dir, layout: str | None = None) -> list[dict]:
    from slamnav.evaluate import load_trajectories
    path = Path(run_dir) / f"evaluation{evaluation_suffix(run_dir, layout)}_trajectories.npz"
    if not path.exists():
        raise MissingData(f"no {path.name} in {run_dir}")
    try:
        return load_trajectories(path)
    except (KeyError, ValueError, OSError) as e:
        raise FigureDataError(f"{path}: {e!r}") from None


SLAM_MAP = "slam_map.npz"           # a published run's last SLAM map (results/ has no checkpoints)


def read_slam_map(run_dir) -> tuple[np.ndarray, float]:
    """The run's last SLAM map: the best particle's occupancy probabilities (row 0 at ymin)
    and the cell size, from ``checkpoint/state.pt`` (a filter is rebuilt from the saved state,
    :meth:`slamnav.slam.RBPF.load_state_dict`), else from the ``slam_map.npz`` that publishing
    wrote (:func:`save_slam_map`). MissingData when the run has no filter."""
    path = Path(run_dir) / "checkpoint" / "state.pt"
    if not path.exists():
        stored = Path(run_dir) / SLAM_MAP
        if not stored.exists():
            raise MissingData(f"no checkpoint/state.pt or {SLAM_MAP} in {run_dir}")
        try:
            with np.load(stored) as z:
                return np.asarray(z["probabilities"], dtype=np.float64), float(z["resolution"])
        except (KeyError, ValueError, OSError) as e:
            raise FigureDataError(f"{stored}: {e!r}") from None
    from slamnav.rl.checkpoint import load_checkpoint
    from slamnav.slam import RBPF
    from slamnav.state import from_saveable
    try:
        saved = load_checkpoint(path).get("slam")
    except Exception as e:                       # a torch unpickling error has no common base
        raise FigureDataError(f"{path}: cannot be loaded ({type(e).__name__}: {e})") from None
    if saved is None:
        raise MissingData(f"{run_dir} runs without SLAM: its checkpoint holds no map")
    st = from_saveable(saved)
    try:
        cfg = read_config(run_dir)
        slam = RBPF(bounds=tuple(np.asarray(st["bounds"], float)), resolution=float(st["resolution"]),
                    n_particles=int(st["n_particles"]), seed=0, **dataclasses.asdict(cfg.slam.options))
        slam.load_state_dict(st)
    except (KeyError, ValueError) as e:
        raise FigureDataError(f"{path}: the SLAM state does not load ({e!r})") from None
    return slam.probabilities(), float(st["resolution"])


def save_slam_map(src_run, dst_run) -> Path | None:
    """Write ``dst_run/slam_map.npz`` (float32 probabilities and the cell size, ≈ 2 KB) from
    ``src_run``'s checkpoint, so that figures over the SLAM map can be drawn from published files;
    None (nothing written) when ``src_run`` has no checkpoint or no filter."""
    from slamnav.atomic import atomic_path
    if not (Path(src_run) / "checkpoint" / "state.pt").exists():
        return None
    try:
        if not read_config(src_run).uses_slam:        # no filter: do not load the checkpoint to find out
            return None
        p, res = read_slam_map(src_run)
    except MissingData:
        return None
    out = Path(dst_run) / SLAM_MAP
    with atomic_path(out, suffix=".npz") as tmp:
        np.savez_compressed(tmp, probabilities=p.astype(np.float32), resolution=np.float64(res))
    return out


def find_tour(run_dir) -> Path:
    """The run's tour result: ``tour.json``, else the one ``tour_LAYOUT.json`` there is."""
    d = Path(run_dir)
    if (d / "tour.json").exists():
        return d / "tour.json"
    found = sorted(d.glob("tour_*.json"))
    if not found:
        raise MissingData(f"no tour*.json in {d} (run `slamnav evaluate {d} --tour`)")
    return found[0]


def read_tour(run_dir) -> dict:
    """The tour summary with its ``trajectory`` (T, 2) and ``layout`` name."""
    path = find_tour(run_dir)
    tour = read_json(path)
    traj_path = path.with_name(path.stem + "_trajectory.npy")
    if not traj_path.exists():
        raise MissingData(f"no {traj_path.name} beside {path.name} in {path.parent}")
    try:
        traj = np.load(traj_path, allow_pickle=False)
        tour["trajectory"] = np.asarray(traj, float).reshape(-1, 2)
    except ValueError as e:
        raise FigureDataError(f"{traj_path}: {e}") from None
    tour.setdefault("layout", "tour")
    return tour


def split_offsets(points, offsets, name: str) -> list[np.ndarray]:
    """Concatenated points and the start index of each piece (plus the end) -> the pieces."""
    p = np.asarray(points, float).reshape(-1, 2)
    o = np.asarray(offsets, int).reshape(-1)
    if len(o) < 1 or o[0] != 0 or o[-1] != len(p) or np.any(np.diff(o) < 0):
        raise FigureDataError(f"{name}: offsets must rise from 0 to the number of points ({len(p)}), got {o.tolist()}")
    return [p[o[k]:o[k + 1]] for k in range(len(o) - 1)]


def sim2real_files(run_dir) -> Path:
    """Where a run's sim-to-real files are: ``RUN_DIR/sim2real/``, or ``run_dir`` itself when it
    is such a directory (a campaign's ``ROOT/PROFILE/sim2real/seedK``)."""
    d = Path(run_dir)
    return d / "sim2real" if (d / "sim2real").is_dir() or not (d / "metrics.json").exists() else d


def _sim2real_layout(d: Path):
    """The arena of the sim-to-real runs: ``metrics.json``'s ``layout``, else the run's config."""
    metrics = sim2real_files(d) / "metrics.json"
    if metrics.exists():
        lay = read_json(metrics).get("layout")
        if isinstance(lay, str) and lay:
            return lay
    try:
        return training_layout(d)
    except MissingData:
        return None


def sim2real_iterations(run_dir) -> list[int]:
    """The iterations K that have a ``sim2real/trajectories_iterK.npz`` (sorted)."""
    out = []
    for p in sim2real_files(run_dir).glob("trajectories_iter*.npz"):
        k = p.name[len("trajectories_iter"):-len(".npz")]
        if k.isdigit():
            out.append(int(k))
    return sorted(out)


def read_sim2real_trajectories(run_dir, iteration="first") -> dict:
    """Paired simulated and "real" trajectories of one iteration of the sim-to-real loop:
    ``{"sim": [(T, 2)], "real": [(T, 2)], "targets": (n, 2), "iteration": K or None,
    "layout": name or None, "sim_label": str}``.

    Two layouts of the files are read. ``sim2real/trajectories_iterK.npz`` (one per iteration,
    :func:`slamnav.sim2real.transfer.save_paired`: ``sim_*``, ``real_*``, optional
    ``reference_*`` points/offsets/outcomes and ``targets``), with the arena from
    ``sim2real/metrics.json``: ``iteration="first"`` pairs π_K in both simulators at the first K
    (Fig. 7.16); ``"last"`` pairs the real robot at the last K with the reference path, π_0 in
    the simulator (Fig. 7.18: the trajectory learned in simulation that the real robot should
    now follow). Or one ``sim2real/trajectories.npz`` with ``real_points, real_offsets,
    sim_points, sim_offsets, targets`` and optional ``iteration`` (one per pair) and ``layout``.
    """
    d = Path(run_dir)
    its = sim2real_iterations(d)
    if its:
        k = {"first": its[0], "last": its[-1]}.get(iteration, iteration)
        path = sim2real_files(d) / f"trajectories_iter{k}.npz"
        if not path.exists():
            raise MissingData(f"no {path.name} in {path.parent}")
        try:
            with np.load(path, allow_pickle=False) as z:
                real = split_offsets(z["real_points"], z["real_offsets"], f"{path}: real")
                use_ref = iteration == "last" and k != its[0] and "reference_points" in z.files
                key = "reference" if use_ref else "sim"
                sim = split_offsets(z[f"{key}_points"], z[f"{key}_offsets"], f"{path}: {key}")
                targets = np.asarray(z["targets"], float).reshape(-1, 2)
        except KeyError as e:
            raise FigureDataError(f"{path}: missing array {e}") from None
        except ValueError as e:
            raise FigureDataError(f"{path}: {e}") from None
        out = {"real": real, "sim": sim, "targets": targets, "iteration": k, "layout": _sim2real_layout(d),
               "sim_label": "simulated, policy 0" if use_ref else "simulated"}
    else:
        out = _read_single_sim2real(d, iteration)
    if not (len(out["real"]) == len(out["sim"]) == len(out["targets"])):
        raise FigureDataError(f"{d / 'sim2real'}: {len(out['real'])} real and {len(out['sim'])} simulated "
                              f"trajectories for {len(out['targets'])} targets")
    return out


def _read_single_sim2real(d: Path, iteration) -> dict:
    path = sim2real_files(d) / "trajectories.npz"
    if not path.exists():
        raise MissingData(f"no sim2real/trajectories_iterK.npz or sim2real/trajectories.npz in {d}")
    try:
        with np.load(path, allow_pickle=False) as z:
            real = split_offsets(z["real_points"], z["real_offsets"], f"{path}: real")
            sim = split_offsets(z["sim_points"], z["sim_offsets"], f"{path}: sim")
            targets = np.asarray(z["targets"], float).reshape(-1, 2)
            its = np.asarray(z["iteration"], int).reshape(-1) if "iteration" in z.files else None
            layout = str(z["layout"]) if "layout" in z.files else None
    except KeyError as e:
        raise FigureDataError(f"{path}: missing array {e}") from None
    except ValueError as e:
        raise FigureDataError(f"{path}: {e}") from None
    k = None
    if its is not None:
        if len(its) != len(targets):
            raise FigureDataError(f"{path}: {len(its)} iteration values for {len(targets)} targets")
        k = {"first": its.min(), "last": its.max()}.get(iteration, iteration) if len(its) else None
        keep = np.flatnonzero(its == k)
        real, sim, targets = [real[i] for i in keep], [sim[i] for i in keep], targets[keep]
    return {"real": real, "sim": sim, "targets": targets, "iteration": k, "layout": layout, "sim_label": "simulated"}


def sim2real_staged(run_dir) -> bool:
    """Whether the sim-to-real files hold more than one iteration (so Figs. 7.16 and 7.18 differ)."""
    d = Path(run_dir)
    if len(sim2real_iterations(d)) > 1:
        return True
    path = sim2real_files(d) / "trajectories.npz"
    if not path.exists():
        return False
    try:
        with np.load(path, allow_pickle=False) as z:
            return "iteration" in z.files and len(np.unique(z["iteration"])) > 1
    except (ValueError, OSError):
        return False


def read_summary(sweep_dir) -> list[dict]:
    rows = read_json(Path(sweep_dir) / "summary.json")
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "arm" in r and "seed" in r for r in rows):
        raise FigureDataError(f"{Path(sweep_dir) / 'summary.json'}: expected a list of per-run dicts "
                              "with 'arm' and 'seed'")
    return rows


def sweep_runs(sweep_dir, summary: list[dict]) -> dict[str, list[Path]]:
    """Arm -> its run directories ``SWEEP_DIR/ARM/seedK`` (in seed order), those that exist."""
    runs: dict[str, list[Path]] = {}
    for r in sorted(summary, key=lambda r: (str(r["arm"]), int(r["seed"]))):
        d = Path(sweep_dir) / str(r["arm"]) / f"seed{int(r['seed'])}"
        if d.is_dir():
            runs.setdefault(str(r["arm"]), []).append(d)
    return runs


# --- statistics -----------------------------------------------------------------------------


def rolling_ratio(flags, window: int) -> np.ndarray:
    """Trailing mean of 0/1 ``flags``: ``r_e = (1/m) Σ_{k=e−m+1..e} flags_k`` with
    ``m = min(window, e)`` (1-based e), so the first episodes average what there is."""
    f = np.asarray(flags, float)
    if window < 1:
        raise ValueError(f"window: must be >= 1, got {window}")
    c = np.r_[0.0, np.cumsum(f)]
    e = np.arange(1, len(f) + 1)
    start = np.maximum(e - window, 0)
    return (c[e] - c[start]) / (e - start)


def default_window(n_episodes: int) -> int:
    """The rolling window of the crash-ratio figures: a tenth of the episodes, at most 50
    (2000 episodes -> 50, 40 -> 4, 4 -> 1)."""
    return int(min(50, max(1, n_episodes // 10)))


def t_quantile(n: int, confidence: float = 0.95) -> float:
    """``t_{(1+confidence)/2, n−1}``, the Student-t quantile of a two-sided interval."""
    from scipy.stats import t
    return float(t.ppf((1 + confidence) / 2, n - 1))


def seed_interval(values, confidence: float = 0.95):
    """Per column of ``values`` (seeds × points; NaN = that seed has no value there):
    ``(mean, lo, hi, n)`` with ``lo, hi = mean ∓ t_{(1+c)/2, n−1} · s / √n`` over the n seeds
    that have a value; ``lo = hi = mean`` where n = 1, NaN where n = 0."""
    v = np.atleast_2d(np.asarray(values, float))
    ok = np.isfinite(v)
    n = ok.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(ok, v, 0.0).sum(axis=0) / n
        dev = np.where(ok, v - mean, 0.0)
        s = np.sqrt((dev ** 2).sum(axis=0) / (n - 1))
    half = np.zeros(v.shape[1])
    for k in np.unique(n[n >= 2]):
        cols = n == k
        half[cols] = t_quantile(int(k), confidence) * s[cols] / math.sqrt(k)
    mean = np.where(n > 0, mean, np.nan)
    return mean, mean - half, mean + half, n


def on_common_grid(xs: list[np.ndarray], ys: list[np.ndarray], grid=None):
    """Seeds' (x, y) series (e.g. Q at logged training steps) on the union of their x values
    (or on ``grid``, which must contain them all): ``(grid, seeds × len(grid) array)`` with NaN
    where a seed has no value at that x."""
    if grid is None:
        grid = np.unique(np.concatenate([np.asarray(x, float) for x in xs])) if xs else np.empty(0)
    grid = np.asarray(grid, float)
    out = np.full((len(xs), len(grid)), np.nan)
    for i, (x, y) in enumerate(zip(xs, ys)):
        out[i, np.searchsorted(grid, np.asarray(x, float))] = y
    return grid, out
