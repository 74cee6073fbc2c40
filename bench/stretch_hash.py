"""Hashes of a short training stretch, to check that a change is exact.

Trains the thesis setup (SLAM 30 particles with the map term, DDPG 3 × 512) for ``--steps``
steps and prints SHA-256 prefixes of the actor's weights and of the filter's particles,
weights, maps and hit offsets. Run it on the code before and after a change that should not
change any number the loop computes: the same hashes mean the same run, bit for bit, on this
machine (another processor or library build may give other hashes for both).

    python bench/stretch_hash.py --resolution 0.01 --steps 700 --seed 0
"""

import argparse
import hashlib
import os
import tempfile

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch

from slamnav.config import load_config
from slamnav.train import Trainer


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=700, help="steps after the 300-step warm-up")
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = load_config("thesis", [f"slam.resolution={args.resolution}", "slam.n_particles=30", "map_term=true",
                                 "pose_source=slam", "warmup_steps=300", "checkpoint_every=1000000",
                                 "episodes=100000", f"seed={args.seed}"])
    with tempfile.TemporaryDirectory() as tmp:
        tr = Trainer(cfg, tmp)
        while tr.progress.total_steps < 300 + args.steps:
            tr.run(progress_bar=False, stop_after=1)
        actor = hashlib.sha256()
        for _, v in sorted(tr.setup.agent.actor.state_dict().items()):
            actor.update(v.numpy().tobytes())
        s = tr.setup.slam
        slam = hashlib.sha256()
        for a in (s.particles, s.log_weights, s.maps.padded(), s.maps.hit_offset):
            slam.update(a.tobytes())
        print(f"resolution {args.resolution} seed {args.seed}: {tr.progress.total_steps} steps, "
              f"{s.n_scans} processed scans")
        print(f"actor {actor.hexdigest()[:16]}  slam {slam.hexdigest()[:16]}")


if __name__ == "__main__":
    main()
