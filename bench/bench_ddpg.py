"""Benchmark of slamnav's DDPG (prints figures; asserts nothing).

1. Time per DDPG update with the thesis networks (14-D observation, 2-D action, actor and
   critic 3 x 512, batch 64) beside a *floor* measured in the same run: the same matrix
   products the update performs (forward passes of target actor, target critic, critic,
   actor, critic; the backward products for the critic's and the actor's gradients), done
   in plain torch into preallocated outputs, with nothing else -- no activations, no loss,
   no optimiser, no soft update, no replay. Target: update <= 1.5 x floor. The fast engine's
   autograd variant and the reference engine (``engine="reference"``: autograd,
   ``torch.optim.Adam(...).step()``, explicit soft update) are printed too, for comparison.
2. Environment steps per second of DDPG training on Pendulum-v1, ours (``train_gym``) vs
   Stable-Baselines3's DDPG with identical network sizes (3 x 512), batch 64, replay 1e5,
   OU noise, the same warm-up and one gradient step per env step. Target: ours / SB3 >= 1.5.
   SB3 is a benchmark-only requirement (bench/requirements.txt); without it part 2 is skipped.

Both parts use one torch thread and flush-to-zero for subnormal floats (which our agent
switches on, see DDPG's docstring) for *both* contenders. Timings interleave the
contenders in rounds and report medians, so that load from other processes hits both.

3. What the first ``torch.optim.Adam(...)`` of a process costs (it imports ``torch._dynamo``),
   in fresh interpreters, median of a few.

Run: ``python bench/bench_ddpg.py [--quick]``
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slamnav.rl.ddpg import DDPG, DDPGConfig  # noqa: E402
from slamnav.rl.loop import train_gym  # noqa: E402

OBS, ACT, HIDDEN, BATCH = 14, 2, (512, 512, 512), 64
NAV_LOW, NAV_HIGH = np.array([0.0, -1.0]), np.array([0.25, 1.0])


# --------------------------------------------------------------------------------------
# Part 1: update vs matrix-product floor
# --------------------------------------------------------------------------------------
class ProductFloor:
    """Exactly the matrix products of one (hand-derived) DDPG update, into preallocated outputs.

    Shapes for obs 14, action 2, hidden 3 x 512, batch 64, critic action at layer 2:
    forward: 5 networks x 4 layers (20 ``addmm``); critic parameter gradients: 7 ``mm``;
    dQ/da through the critic: 3 ``mm``; actor parameter gradients: 7 ``mm``.
    """

    def __init__(self, agent: DDPG):
        def weights(net):
            return [(l.weight.detach().clone(), l.bias.detach().clone()) for l in [*net.layers, net.out]]

        self.A, self.C = weights(agent.actor), weights(agent.critic)
        self.At, self.Ct = weights(agent.actor_target), weights(agent.critic_target)
        g = torch.Generator().manual_seed(0)
        self.s, self.s2 = torch.randn(BATCH, OBS, generator=g), torch.randn(BATCH, OBS, generator=g)
        self.a = torch.rand(BATCH, ACT, generator=g)
        self.dq = torch.randn(BATCH, 1, generator=g)
        H = HIDDEN[0]
        self.h = [torch.empty(BATCH, H) for _ in range(3)]
        self.cat = torch.empty(BATCH, H + ACT)
        self.g = [torch.empty(BATCH, H) for _ in range(3)]
        self.out_a, self.q = torch.empty(BATCH, ACT), torch.empty(BATCH, 1)
        self.d = [torch.empty(BATCH, H) for _ in range(4)]
        self.da = torch.empty(BATCH, ACT)
        self.gA = [torch.empty_like(w) for w, _ in self.A]
        self.gC = [torch.empty_like(w) for w, _ in self.C]

    def _actor(self, P, x):
        torch.addmm(P[0][1], x, P[0][0].t(), out=self.h[0])
        torch.addmm(P[1][1], self.h[0], P[1][0].t(), out=self.h[1])
        torch.addmm(P[2][1], self.h[1], P[2][0].t(), out=self.h[2])
        return torch.addmm(P[3][1], self.h[2], P[3][0].t(), out=self.out_a)

    def _critic(self, P, x):
        H = HIDDEN[0]
        torch.addmm(P[0][1], x, P[0][0].t(), out=self.g[0])
        torch.addmm(P[1][1], self.cat, P[1][0].t(), out=self.g[1])
        torch.addmm(P[2][1], self.g[1], P[2][0].t(), out=self.g[2])
        torch.addmm(P[3][1], self.g[2], P[3][0].t(), out=self.q)
        return H

    def __call__(self):
        C, A, d, H = self.C, self.A, self.d, HIDDEN[0]
        self._actor(self.At, self.s2)
        self._critic(self.Ct, self.s2)
        self._critic(C, self.s)
        # critic parameter gradients
        torch.mm(self.dq.t(), self.g[2], out=self.gC[3])
        torch.mm(self.dq, C[3][0], out=d[0])
        torch.mm(d[0].t(), self.g[1], out=self.gC[2])
        torch.mm(d[0], C[2][0], out=d[1])
        torch.mm(d[1].t(), self.cat, out=self.gC[1])
        torch.mm(d[1], C[1][0][:, :H], out=d[2])
        torch.mm(d[2].t(), self.s, out=self.gC[0])
        # actor update: forward, dQ/da, actor parameter gradients
        self._actor(A, self.s)
        self._critic(C, self.s)
        torch.mm(self.dq, C[3][0], out=d[0])
        torch.mm(d[0], C[2][0], out=d[1])
        torch.mm(d[1], C[1][0][:, H:], out=self.da)
        torch.mm(self.da.t(), self.h[2], out=self.gA[3])
        torch.mm(self.da, A[3][0], out=d[0])
        torch.mm(d[0].t(), self.h[1], out=self.gA[2])
        torch.mm(d[0], A[2][0], out=d[1])
        torch.mm(d[1].t(), self.h[0], out=self.gA[1])
        torch.mm(d[1], A[1][0], out=d[2])
        torch.mm(d[2].t(), self.s, out=self.gA[0])


def _filled_agent(**config) -> DDPG:
    agent = DDPG(OBS, NAV_LOW, NAV_HIGH, DDPGConfig(**config), seed=0)
    rng = np.random.default_rng(0)
    for _ in range(5000):
        agent.observe(rng.standard_normal(OBS), rng.uniform(NAV_LOW, NAV_HIGH), rng.standard_normal(),
                      rng.standard_normal(OBS), bool(rng.random() < 0.05))
    return agent


def _per_call(fn, n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def bench_update(rounds: int, calls: int) -> None:
    manual, autograd = _filled_agent(grad_engine="manual"), _filled_agent(grad_engine="autograd")
    reference = _filled_agent(engine="reference")
    floor = ProductFloor(manual)
    for fn in (floor, manual.update, autograd.update, reference.update):  # warm up (lazy inits, page faults)
        _per_call(fn, 20)
    t_floor, t_manual, t_auto, t_ref = [], [], [], []
    for _ in range(rounds):
        t_floor.append(_per_call(floor, calls))
        t_manual.append(_per_call(manual.update, calls))
        t_auto.append(_per_call(autograd.update, calls))
        t_ref.append(_per_call(reference.update, calls))
        t_floor.append(_per_call(floor, calls))
    print(f"[1] DDPG update, thesis networks (obs {OBS}, action {ACT}, 3 x 512, batch {BATCH}), "
          f"{rounds} rounds x {calls} calls; per call: median round (best round)")
    f, fb = statistics.median(t_floor) * 1e3, min(t_floor) * 1e3
    print(f"    floor (matrix products only, plain torch) : {f:7.3f} ms ({fb:.3f})")
    fast = statistics.median(t_manual) * 1e3
    for name, t in (("fast, grad_engine='manual'  ", t_manual), ("fast, grad_engine='autograd'", t_auto),
                    ("reference                   ", t_ref)):
        m, mb = statistics.median(t) * 1e3, min(t) * 1e3
        target = "  (target <= 1.5)" if t is t_manual else f"  {m / fast:.2f} x the fast engine"
        print(f"    update, engine {name}: {m:7.3f} ms ({mb:.3f})   "
              f"ratio to floor {m / f:.2f} ({mb / fb:.2f}){target}")


# --------------------------------------------------------------------------------------
# Part 3: the first torch.optim.Adam of a process
# --------------------------------------------------------------------------------------
_PROBE = """
import sys, time
t = time.perf_counter(); import torch; t_torch = time.perf_counter() - t
p = [torch.nn.Parameter(torch.zeros(3))]
kind = sys.argv[1]
t = time.perf_counter()
if kind == "dynamo":
    import torch._dynamo
else:
    torch.optim.Adam(p, lr=1e-3, **({"fused": True} if kind == "fused" else {"foreach": False}))
t_first = time.perf_counter() - t
t = time.perf_counter(); torch.optim.Adam(p, lr=1e-3); t_second = time.perf_counter() - t
print(t_torch, t_first, t_second, "torch._dynamo" in sys.modules)
"""


def bench_optimiser_constructor(repeats: int) -> None:
    print(f"[3] first torch.optim.Adam(...) in a fresh process (median of {repeats} processes)")
    for kind, label in (("loop", "Adam(foreach=False)  (reference engine)"),
                        ("fused", "Adam(fused=True)     (fast engine)"),
                        ("dynamo", "import torch._dynamo alone")):
        runs = [subprocess.run([sys.executable, "-c", _PROBE, kind], capture_output=True, text=True, check=True,
                               env={"OMP_NUM_THREADS": "1", "PATH": ""}).stdout.split() for _ in range(repeats)]
        torch_s, first_s, second_s = (statistics.median(float(r[i]) for r in runs) for i in range(3))
        print(f"    {label}: {first_s:5.2f} s (import torch {torch_s:.2f} s; a second Adam "
              f"{second_s * 1e3:.2f} ms; torch._dynamo imported: {runs[0][3]})")


# --------------------------------------------------------------------------------------
# Part 2: env-steps/s on Pendulum-v1, ours vs Stable-Baselines3
# --------------------------------------------------------------------------------------
def _ours(steps: int, warmup: int, seed: int) -> float:
    import gymnasium as gym

    env = gym.make("Pendulum-v1")
    agent = DDPG(3, env.action_space.low, env.action_space.high,
                 DDPGConfig(hidden=HIDDEN, batch_size=BATCH, buffer_size=100_000, noise="ou"), seed=seed)
    t = time.perf_counter()
    train_gym(agent, env, total_steps=steps, warmup=warmup, seed=seed)
    return steps / (time.perf_counter() - t)


def _sb3(steps: int, warmup: int, seed: int) -> float:
    import gymnasium as gym
    from stable_baselines3 import DDPG as SB3DDPG
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    env = gym.make("Pendulum-v1")
    model = SB3DDPG("MlpPolicy", env, learning_rate=1e-3, buffer_size=100_000, learning_starts=warmup,
                    batch_size=BATCH, tau=1e-3, gamma=0.99, train_freq=1, gradient_steps=1,
                    action_noise=OrnsteinUhlenbeckActionNoise(np.zeros(1), 0.2 * np.ones(1), theta=0.15),
                    policy_kwargs=dict(net_arch=list(HIDDEN)), seed=seed, device="cpu", verbose=0)
    t = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - t)


def bench_training(steps: int, warmup: int, rounds: int) -> None:
    try:
        import stable_baselines3
    except ImportError:
        print("[2] Stable-Baselines3 is not installed: skipping the env-steps/s comparison.")
        print("    Install the benchmark requirements:  pip install -r bench/requirements.txt")
        return
    ours, sb3 = [], []
    for r in range(rounds):
        ours.append(_ours(steps, warmup, seed=r))
        sb3.append(_sb3(steps, warmup, seed=r))
    o, s = statistics.median(ours), statistics.median(sb3)
    print(f"[2] DDPG training on Pendulum-v1: {steps} env steps ({warmup} warm-up), one update per step, "
          f"actor/critic 3 x 512, batch {BATCH}, median of {rounds} rounds")
    print(f"    ours (slamnav.rl DDPG + train_gym)      : {o:7.1f} env-steps/s")
    print(f"    Stable-Baselines3 {stable_baselines3.__version__} DDPG         : {s:7.1f} env-steps/s "
          f"(its critic takes the action at the input layer)")
    print(f"    ratio ours / SB3                        : {o / s:.2f}  (target >= 1.5)")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and steps (a smoke run)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    print(f"torch {torch.__version__}, 1 thread, flush-denormal on, {platform.processor() or platform.machine()}")
    if args.quick:
        bench_update(rounds=3, calls=20)
        bench_training(steps=600, warmup=200, rounds=1)
        bench_optimiser_constructor(repeats=1)
    else:
        bench_update(rounds=15, calls=40)
        bench_training(steps=2500, warmup=500, rounds=3)
        bench_optimiser_constructor(repeats=5)


if __name__ == "__main__":
    main()
