"""Does the exploration noise of Algorithm 9's fine-tuning make its iterations drift? A probe.

The medium campaign's sim-to-real (:mod:`slamnav.experiments.sim2real_sweep`) fine-tunes each
iteration's policy with the run's own OU noise (σ 0.2 in action units). Its iterations moved the
gap robot's paths *away* from π₀'s simulated path (claim b1 disagrees). This probe re-runs the
same procedure on the same source policies (the medium exp2 ``env1-exp-map`` runs) with the
fine-tuning noise scaled (``finetune_noise_scale`` of :class:`~slamnav.sim2real.Sim2RealConfig`),
everything else as in the campaign, and tabulates the trajectory mismatches and success per
scale and seed; scale 1 is the campaign's own result, read from its directory.

``python -m slamnav.studies.sim2real_noise run ROOT --scales 0.25,0 --seeds 0-1 --out OUT``
runs what is missing (``ROOT`` is a sweep root holding ``medium/exp2/env1-exp-map/seedK`` with
checkpoints); ``... table --out OUT --campaign results/medium/sim2real`` writes ``OUT/sim2real_noise.md``
from the stored ``metrics.json`` files alone (``run`` keeps only the small files, so ``OUT``
can be committed as it is).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

PROFILE = "medium"
KEEP = ("metrics.json", "iterations.csv", "losses.csv")        # small files; the rest is dropped


def probe_dir(out, scale: float, seed: int) -> Path:
    return Path(out) / f"scale{scale:g}" / f"seed{seed}"


def run(root, scales, seeds, out, log=print, profile: str = PROFILE) -> list[Path]:
    """Algorithm 9 (M = 3, ``profile``'s sizes) with ``finetune_noise_scale`` = each of ``scales``
    on each seed's source run; skips a (scale, seed) that finished (:func:`sim2real_sweep.finished`)."""
    from slamnav.experiments.sim2real_sweep import ITERATIONS, SOURCE, finished
    from slamnav.experiments.sweep import run_dir
    from slamnav.sim2real.algorithm9 import run_algorithm9
    done = []
    for scale in scales:
        for seed in seeds:
            d = probe_dir(out, scale, seed)
            if finished(d, ITERATIONS):
                log(f"{d}: finished, skipped")
                done.append(d)
                continue
            src = run_dir(root, SOURCE[0], profile, SOURCE[1], seed)
            work = d.with_name(f".{d.name}.work")
            run_algorithm9(src, ITERATIONS, profile, None, work, lambda m: log(f"seed{seed} scale {scale:g}: {m}"),
                           overrides=[f"finetune_noise_scale={scale:g}"], label=f"scale{scale:g} seed{seed}")
            d.mkdir(parents=True, exist_ok=True)
            for name in KEEP:
                shutil.copy(work / name, d / name)
            shutil.rmtree(work)
            done.append(d)
    return done


def _row(metrics_file: Path, scale: float, seed: int) -> dict:
    m = json.loads(metrics_file.read_text())
    it = m["iterations"]
    return {"scale": scale, "seed": seed, "ref_before": it[0]["mismatch_reference"],
            "ref_after": it[-1]["mismatch_reference"], "own_after": it[-1]["mismatch"],
            "success_before": it[0]["real_success"], "success_after": it[-1]["real_success"],
            "iterations": len(it) - 1}


def collect(out, campaign) -> list[dict]:
    """One row per (scale, seed): the probe's runs under ``out`` and, as scale 1, the campaign's
    seeds (``campaign``: a ``results/PROFILE/sim2real`` directory) that the probe also ran."""
    out = Path(out)
    rows = [_row(f, float(f.parent.parent.name[len("scale"):]), int(f.parent.name[len("seed"):]))
            for f in sorted(out.glob("scale*/seed*/metrics.json"))]
    for seed in sorted({r["seed"] for r in rows}):
        f = Path(campaign) / f"seed{seed}" / "metrics.json"
        if f.exists():
            rows.append(_row(f, 1.0, seed))
    return sorted(rows, key=lambda r: (-r["scale"], r["seed"]))


def markdown(rows: list[dict]) -> str:
    md = ["# Sim-to-real: the fine-tuning's exploration noise (a probe)\n",
          "Algorithm 9 (M = 3, the medium profile) on the medium exp2 `env1-exp-map` policies, with the "
          "fine-tuning's OU σ scaled (`finetune_noise_scale` × the runs' σ of 0.2; 1 is the campaign's run, "
          "`results/medium/sim2real/`). Mismatch: mean distance (m) between paired trajectories on the "
          "same targets; \"vs π₀ in sim\" is claim b1's quantity, \"vs own sim\" claim b2's. Made by "
          "`python -m slamnav.studies.sim2real_noise table` from the stored `metrics.json` files.\n",
          "| noise scale | seed | mismatch vs π₀ in sim: before → after | mismatch vs own sim, after "
          "| real success: before → after |", "|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['scale']:g} | {r['seed']} | {r['ref_before']:.3f} → "
                  f"{r['ref_after']:.3f} | {r['own_after']:.3f} | {100 * r['success_before']:.0f} % → "
                  f"{100 * r['success_after']:.0f} % |")
    return "\n".join(md) + "\n"


def write_table(out, campaign) -> str:
    from slamnav.atomic import write_text
    rows = collect(out, campaign)
    if not rows:
        raise ValueError(f"no probe results (scale*/seed*/metrics.json) under {out}")
    md = markdown(rows)
    write_text(Path(out) / "sim2real_noise.md", md)
    return md


def _floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}") from None
    if not vals or any(v < 0 for v in vals):
        raise argparse.ArgumentTypeError(f"scales must be ≥ 0: {text!r}")
    return vals


def main(argv=None) -> int:
    from slamnav.experiments.definitions import parse_seeds
    p = argparse.ArgumentParser(prog="python -m slamnav.studies.sim2real_noise", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="Algorithm 9 with scaled fine-tuning noise on the medium exp2 policies, then the table")
    r.add_argument("root", help="sweep root with medium/exp2/env1-exp-map/seedK (with checkpoints)")
    r.add_argument("--scales", type=_floats, default=[0.25, 0.0], help="comma-separated (default 0.25,0)")
    r.add_argument("--seeds", default="0-1")
    t = sub.add_parser("table", help="sim2real_noise.md from the stored metrics.json files")
    for q in (r, t):
        q.add_argument("--out", default="results/diagnosis/sim2real_noise")
        q.add_argument("--campaign", default="results/medium/sim2real", help="the scale-1 results (seedK/metrics.json)")
    a = p.parse_args(argv)
    try:
        if a.cmd == "run":
            run(a.root, a.scales, parse_seeds(a.seeds), a.out)
        print(write_table(a.out, a.campaign), end="")
    except (ValueError, OSError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
