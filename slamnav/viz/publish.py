"""Publish a profile's sweeps into ``results/``: the small files only, then tables, figures, gallery
(in viz because it draws the figures; the experiments package never imports viz).

``python -m slamnav.viz.publish SRC_ROOT DST_ROOT PROFILE`` copies, for every
experiment, the finished runs of ``SRC_ROOT/PROFILE/EXPERIMENT`` (CSVs, JSONs, TOMLs and the
trajectory arrays: never checkpoints or replay buffers, see :data:`sweep.SMALL_FILES`) and
its ``summary.json`` into ``DST_ROOT`` (and, for a SLAM run, its last map as ``slam_map.npz``,
about 2 KB, from the checkpoint), then re-makes the tables
(:func:`analysis.reanalyze`), every figure the copied files support (``figures/`` with
``captions.json``) and ``DST_ROOT/PROFILE/index.html``. A run that is not finished is left
out (a sweep resumes it from its checkpoint, which stays in ``SRC_ROOT``); the sweep's
``summary.json`` is rewritten to the published runs only (those already in ``DST_ROOT`` and those
just copied: a source holding only some seeds or arms adds them), so the tables never count a
run whose files are not there.

The sim-to-real of §7.5 (``SRC_ROOT/PROFILE/sim2real/seedK``) is published the same way: the
finished seeds' small files (metrics, CSVs, trajectory and transition arrays, and those of each
``iterK/`` fine-tuning run; never ``difference_model.pt`` or checkpoints) go to
``DST_ROOT/PROFILE/sim2real/seedK``, and its ``summary.json`` and tables are made from them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def publish(src_root, dst_root, profile: str) -> dict:
    """Returns {experiment: runs published}."""
    from slamnav.atomic import write_text
    from slamnav.experiments.analysis import reanalyze
    from slamnav.experiments.definitions import EXPERIMENTS
    from slamnav.experiments.metrics import run_metrics
    from slamnav.experiments.definitions import PROFILES
    from slamnav.experiments.sweep import adopt_finished, run_finished, run_dir, sweep_dir
    from slamnav.viz.figures import render_reported, sweep_figures
    from slamnav.viz.figures_data import SLAM_MAP, save_slam_map
    from slamnav.viz.gallery import write_gallery
    done = {}
    for name, exp in EXPERIMENTS.items():
        src = sweep_dir(src_root, name, profile)
        if not src.is_dir():
            continue
        new = {int(p.name[4:]) for p in src.glob("*/seed*") if p.name[4:].isdigit()}
        adopt_finished(src_root, dst_root, name, profile, sorted(new))
        dst = sweep_dir(dst_root, name, profile)              # the runs already published stay in the tables
        seeds = sorted(new | {int(p.name[4:]) for p in dst.glob("*/seed*") if p.name[4:].isdigit()})
        rows = []
        for arm in exp.arms:
            for seed in seeds:
                d = run_dir(dst_root, name, profile, arm.name, seed)
                if run_finished(d, arm):
                    rows.append(run_metrics(d, PROFILES[profile].converge) | {"arm": arm.name, "seed": seed})
                    if not (d / SLAM_MAP).exists():          # Fig. 6.4 over the SLAM map, without a checkpoint
                        save_slam_map(run_dir(src_root, name, profile, arm.name, seed), d)
        if not rows:
            continue
        rows.sort(key=lambda r: (r["arm"], r["seed"]))
        out = sweep_dir(dst_root, name, profile)
        write_text(out / "summary.json", json.dumps(rows, indent=1, default=float) + "\n")
        done[name] = len(rows)
    from slamnav.experiments import sim2real_sweep
    s2r = sim2real_sweep.sweep_dir(src_root, sim2real_sweep.NAME, profile)
    seeds = sorted(int(p.name[4:]) for p in s2r.glob("seed*") if p.name[4:].isdigit())
    sim2real_sweep.adopt_finished(src_root, dst_root, profile, seeds)
    if sim2real_sweep.collect(dst_root, profile):
        done["sim2real"] = len(sim2real_sweep.write_summary(dst_root, profile))
    if not done:
        raise FileNotFoundError(f"{src_root}: no finished run of profile {profile!r}")
    reanalyze(dst_root, profile)
    for name in (n for n in done if n in EXPERIMENTS):
        out = sweep_dir(dst_root, name, profile)
        render_reported(sweep_figures(out), out / "figures")
    if "sim2real" in done:                                      # Figs. 7.16–7.18 of every seed
        from slamnav.viz.figures import sim2real_figures
        s2r = sim2real_sweep.sweep_dir(dst_root, sim2real_sweep.NAME, profile)
        for d in sorted(s2r.glob("seed*")):
            render_reported(sim2real_figures(d, f"sim2real {d.name}"), s2r / "figures" / d.name)
    print(f"gallery: {write_gallery(dst_root, profile)}")
    return done


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        print("usage: python -m slamnav.viz.publish SRC_ROOT DST_ROOT PROFILE", file=sys.stderr)
        return 2
    try:
        done = publish(*args)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print("published: " + ", ".join(f"{k} ({v} {'seeds' if k == 'sim2real' else 'runs'})" for k, v in done.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
