"""How often should the RBPF process a scan? Accuracy and cost of the update thresholds.

GMapping processes a scan only after the odometry moved ``linearUpdate`` metres or turned
``angularUpdate`` radians (RBPFOptions.linear_update / angular_update). This script measures,
for several (linear, angular) pairs, on one core:

  laps      the scripted lap of slamnav.slam.run_slam in env1, env2 and the "tour" rooms,
            seeds 0..2: mean and worst SLAM position error (cm), processed scans, map
            precision / recall, RBPF ms per step;
  in loop   the filter inside training (slamnav.train.Trainer, thesis config, random
            warm-up actions: crashes, timeouts and relocalisation at every reset), seeds
            0..1, ``--loop-steps`` steps: mean and 95th-percentile error of the SLAM pose the
            policy sees, and the fraction of steps that processed a scan.

The README's "When to process a scan" table is this script's output.

    python bench/bench_slam_thresholds.py [--pairs 0.1,0.1 0.2,0.25 ...] [--loop-steps 2000]
"""

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

DEFAULT_PAIRS = ["0.1,0.1", "0.2,0.2", "0.2,0.25", "0.25,0.25", "0.5,0.5", "1.0,0.5"]


def laps(lin: float, ang: float, seeds) -> dict:
    from slamnav.demos import run_slam
    out = {}
    for layout in ("env1", "env2", "tour"):
        rows = [run_slam(layout, seed=s, slam_options={"linear_update": lin, "angular_update": ang}).summary()
                for s in seeds]
        out[layout] = {"mean_cm": 100 * np.mean([r["slam_mean_m"] for r in rows]),
                       "max_cm": 100 * max(r["slam_max_m"] for r in rows),
                       "scans": np.mean([r["scans"] for r in rows]),
                       "precision": np.mean([r["map_precision"] for r in rows]),
                       "recall": np.mean([r["map_recall"] for r in rows]),
                       "ms": np.mean([r["ms_per_step"] for r in rows])}
    return out


def in_loop(lin: float, ang: float, seeds, steps: int) -> dict:
    import torch

    from slamnav.config import load_config
    from slamnav.train import Trainer
    torch.set_num_threads(1)
    errs, frac = [], []
    for seed in seeds:
        cfg = load_config("thesis", [f"seed={seed}", f"warmup_steps={steps + 1}", "checkpoint_every=1000000",
                                     "episodes=100000", "agent.hidden=[32, 32]",
                                     f"slam.options={{linear_update={lin}, angular_update={ang}}}"])
        with tempfile.TemporaryDirectory() as tmp:
            tr = Trainer(cfg, tmp)
            env = tr.setup.env.unwrapped
            slam = tr.setup.slam
            e = []
            env.step_hooks.append(lambda en: e.append(float(np.hypot(*(slam.pose[:2] - en.world.pose[:2])))))
            while tr.progress.total_steps < steps:
                tr.run(progress_bar=False, stop_after=1)
        errs.extend(e)
        frac.append(slam.n_scans / slam.n_updates)
    errs = np.array(errs)
    return {"mean_cm": 100 * errs.mean(), "p95_cm": 100 * np.percentile(errs, 95), "processed": np.mean(frac)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", nargs="+", default=DEFAULT_PAIRS, metavar="LIN,ANG",
                    help="update thresholds to compare, metres,radians")
    ap.add_argument("--lap-seeds", type=int, default=3)
    ap.add_argument("--loop-seeds", type=int, default=2)
    ap.add_argument("--loop-steps", type=int, default=2000)
    args = ap.parse_args()
    pairs = []
    for p in args.pairs:
        try:
            lin, ang = (float(v) for v in p.split(","))
        except ValueError:
            ap.error(f"--pairs: '{p}' is not LIN,ANG (two numbers, e.g. 0.2,0.25)")
        pairs.append((lin, ang))
    print("RBPF update thresholds, 30 particles at 5 cm, one core; lap columns: env1 / env2 / tour, "
          f"{args.lap_seeds} seeds; in loop: {args.loop_seeds} seeds x {args.loop_steps} training steps\n")
    print("| linear m / angular rad | lap mean error cm | lap worst cm | lap scans | lap map recall "
          "| in-loop mean / p95 cm | in-loop steps processed | lap RBPF ms/step |")
    print("|---|---|---|---|---|---|---|---|")
    for lin, ang in pairs:
        t0 = time.perf_counter()
        lp = laps(lin, ang, range(args.lap_seeds))
        il = in_loop(lin, ang, range(args.loop_seeds), args.loop_steps)
        k = ("env1", "env2", "tour")
        print(f"| {lin:g} / {ang:g} | " + " / ".join(f"{lp[n]['mean_cm']:.1f}" for n in k)
              + " | " + " / ".join(f"{lp[n]['max_cm']:.0f}" for n in k)
              + " | " + " / ".join(f"{lp[n]['scans']:.0f}" for n in k)
              + " | " + " / ".join(f"{lp[n]['recall']:.2f}" for n in k)
              + f" | {il['mean_cm']:.1f} / {il['p95_cm']:.1f} | {100 * il['processed']:.0f} % | "
              + " / ".join(f"{lp[n]['ms']:.2f}" for n in k) + f" |   ({time.perf_counter() - t0:.0f} s)",
              flush=True)


if __name__ == "__main__":
    main()
