"""End-to-end training throughput at the thesis's settings.

Runs the real training loop (slamnav.train.Trainer: NavEnv + RBPF SLAM in the loop + the map
term + DDPG with 3 × 512 networks, batch 64, one update per step) for a number of steps after
the warm-up, timing every DDPG update inside it; then times the same number of DDPG updates
alone on the same agent. Prints, measured in the same run on one core:

  end-to-end steps/s, update-only updates/s, the overhead share (everything that is not the
  update: env, lidar, SLAM, reward, replay insert, acting) — target ≤ 25 % of wall time — and
  the projected wall time of one full thesis run (2000 episodes; the thesis's 229 558 steps).

    python bench/bench_train.py [--steps 1500] [--resolution 0.05] [--particles 30] [--seed 0 | --seeds 0-2]

The loop's workload follows the policy being learned (episode lengths, how often the filter
processes a scan), so any change to the numbers the loop computes changes what is timed;
report runs over several seeds (``--seeds 0-2``: one run each, then their range), not one run.
"""

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch

from slamnav.config import load_config
from slamnav.train import Trainer

THESIS_STEPS = 229_558          # Exp 2, Env-1, r_exp, standard RL: steps over 2000 episodes


def measure(args, seed: int) -> float:
    """One run at ``seed``: prints its figures and returns the overhead share."""
    warm = 300
    cfg = load_config("thesis", [f"slam.resolution={args.resolution}", f"slam.n_particles={args.particles}",
                                 f"map_term={args.map_term}", f"pose_source={args.pose_source}", f"warmup_steps={warm}",
                                 "checkpoint_every=1000000", "episodes=100000", f"seed={seed}", *args.set])
    with tempfile.TemporaryDirectory() as tmp:
        tr = Trainer(cfg, tmp)
        agent = tr.setup.agent
        spent = [0.0, 0]
        update = agent.update

        def timed_update():
            t = time.perf_counter()
            out = update()
            spent[0] += time.perf_counter() - t
            spent[1] += 1
            return out
        agent.update = timed_update
        # warm-up episodes (random actions), then the timed stretch
        while tr.progress.total_steps < warm:
            tr.run(progress_bar=False, stop_after=1)
        s0, u0, c0 = tr.progress.total_steps, spent[0], spent[1]
        t0 = time.perf_counter()
        while tr.progress.total_steps - s0 < args.steps:
            tr.run(progress_bar=False, stop_after=1)
        wall = time.perf_counter() - t0
        steps = tr.progress.total_steps - s0
        upd_time, n_upd = spent[0] - u0, spent[1] - c0
        agent.update = update
        t1 = time.perf_counter()
        for _ in range(n_upd):
            update()
        alone = time.perf_counter() - t1
    e2e = steps / wall
    overhead = 1 - upd_time / wall
    slam = (f"SLAM {cfg.slam.n_particles} particles at {cfg.slam.resolution * 100:.0f} cm" if cfg.uses_slam
            else "no SLAM")
    print(f"thesis settings: DDPG 3x512, batch 64, {slam}, map term {args.map_term}, one core, seed {seed}")
    print(f"end-to-end training      {e2e:8.1f} steps/s   ({steps} steps, {wall:.1f} s)")
    print(f"DDPG update alone        {n_upd / alone:8.1f} updates/s (the same agent, same run)")
    print(f"updates inside the loop  {n_upd / upd_time:8.1f} updates/s")
    print(f"overhead (not the update) {100 * overhead:6.1f} % of wall time   target <= 25 %  "
          f"{'OK' if overhead <= 0.25 else 'MISSED'}")
    print(f"projected full thesis run ({THESIS_STEPS} steps): {THESIS_STEPS / e2e / 3600:.1f} h on one core "
          f"(the thesis: 3-4 days)", flush=True)
    return overhead


def seed_list(text: str) -> list[int]:
    """'0-2' or '0,3,5' as a list of seeds."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            return list(range(lo, hi + 1))
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be like 0-2 or 0,3,5, got {text!r}") from None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1500, help="timed steps after the warm-up")
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0, help="the run's seed (the training config's 'seed')")
    ap.add_argument("--seeds", type=seed_list, metavar="LIST",
                    help="several runs, one per seed (e.g. 0-2), then their range")
    ap.add_argument("--map-term", default="true", choices=["true", "false"])
    ap.add_argument("--pose-source", default="slam", choices=["slam", "true"],
                    help="'true' with --map-term false runs without SLAM (the standard arm)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any other config override, e.g. 'slam.options={linear_update=0.1, angular_update=0.1}'")
    args = ap.parse_args()
    torch.set_num_threads(1)
    seeds = args.seeds or [args.seed]
    shares = [measure(args, seed) for seed in seeds]
    if len(shares) > 1:
        lo, hi = 100 * min(shares), 100 * max(shares)
        print(f"overhead over seeds {', '.join(map(str, seeds))}: {lo:.1f}-{hi:.1f} %   target <= 25 %  "
              f"{'OK' if max(shares) <= 0.25 else 'MISSED'} in {sum(s <= 0.25 for s in shares)} of {len(shares)}")


if __name__ == "__main__":
    main()
