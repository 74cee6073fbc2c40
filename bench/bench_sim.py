"""Simulator throughput: env steps per second with random actions.

Prints, for one layout, measured in the same run on one core:
  raw     the pymunk world alone (World.step: 5 substeps per control period), the floor;
  (a)     gym.make(...) env.step with the 10-beam observation only   (target ≥ 10 000 steps/s);
  (b)     the same plus the 180-beam dense scan every step           (target ≥  3 000 steps/s).
Episodes that end (crash / reach / limit) are reset inside the timed loop, as in training.

    python bench/bench_sim.py [--layout env1] [--steps 30000]
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym
import numpy as np

import slamnav  # noqa: F401
from slamnav.sim import World, load_layout


def bench_env(layout, steps, dense, actions):
    env = gym.make(f"slamnav/Nav-{layout.capitalize()}-v0")
    u = env.unwrapped
    env.reset(seed=0)
    episodes = 0
    t0 = time.perf_counter()
    for k in range(steps):
        _, _, term, trunc, _ = env.step(actions[k])
        if dense:
            u.dense_scan()
        if term or trunc:
            env.reset()
            episodes += 1
    return steps / (time.perf_counter() - t0), episodes


def bench_raw(layout, steps, actions):
    world = World(load_layout(layout))
    world.reset(load_layout(layout).start_poses[0])
    t0 = time.perf_counter()
    for k in range(steps):
        world.step(float(actions[k, 0]), float(actions[k, 1]))
    return steps / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layout", default="env1", choices=["env1", "env2", "tour"])
    ap.add_argument("--steps", type=int, default=30000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    actions = np.stack([rng.uniform(0, 0.25, args.steps), rng.uniform(-1, 1, args.steps)], 1).astype(np.float32)
    bench_env(args.layout, 2000, False, actions)                # warm-up
    raw = bench_raw(args.layout, args.steps, actions)
    a, ep_a = bench_env(args.layout, args.steps, False, actions)
    b, ep_b = bench_env(args.layout, args.steps, True, actions)
    print(f"layout {args.layout}, {args.steps} random-action steps, one core")
    print(f"raw pymunk world          {raw:9.0f} steps/s   (floor)")
    print(f"(a) env, 10-beam obs      {a:9.0f} steps/s   {a / raw:5.2f} x raw   target >= 10000  "
          f"{'OK' if a >= 10000 else 'MISSED'}   ({ep_a} resets)")
    print(f"(b) env + dense 180 beams {b:9.0f} steps/s   {b / raw:5.2f} x raw   target >=  3000  "
          f"{'OK' if b >= 3000 else 'MISSED'}")


if __name__ == "__main__":
    main()
