"""The difference model of thesis §6.3.1: d(s, a) ≈ s′_real − s′_sim.

Data (Algorithm 9, first inner loop). The policy drives the "real" robot and every transition
(s_t, a_t, s′_real) is recorded together with the robot's full state before the step. Then the
*training* simulator is put into that state and given the same action (:class:`SimProbe`):

    s′_sim = f_ideal(s_t, a_t)

so the pair (s′_real, s′_sim) differs only by the reality gap. "State" means the true pose
(x, y, θ), the body's linear and angular velocity, the target, and — for a run whose policy
reads odometry — the odometry pose. f_ideal is the training simulator without its sensor noise
(its lidar noise is zero-mean; leaving it out makes the regression target a function of (s, a)
rather than of a noise draw). The bearing component of every difference is wrapped to [−π, π).

Model (Algorithm 9's d). An MLP 16 → 300 → 300 → 300 → 14, ReLU hidden layers, linear output
(§6.3.1.1; the network is :class:`slamnav.rl.networks.QNetwork`, which is exactly such an MLP),
on the input x = (s, a). The thesis does not say how inputs and outputs are scaled; ours are standardised,
x̃ = (x − μ_x)/σ_x and ỹ = (y − μ_y)/σ_y with the statistics of the first training split, so
that each component counts in units of its own spread (a centimetre of range error is not
drowned by a metre of distance). An input with σ < 1e-6 is divided by 1; a target with
σ < 1e-6 is constant in the data, and the model outputs exactly its mean there. Training
minimises the mean squared error in standardised units,

    L = 1/(N·14) Σ_i ‖ d̃(x̃_i) − ỹ_i ‖²,

by Adam on mini-batches ("stochastic gradient descent", §6.3.1), recording the training and
validation loss of every epoch (Fig. 7.17) and keeping the weights of the epoch with the lowest
validation loss. The split is 3:1 (§6.3.1.1) by whole episodes, so that neighbouring,
nearly identical transitions never sit on both sides of it.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from slamnav.rl.checkpoint import load_checkpoint, save_checkpoint
from slamnav.rl.networks import QNetwork
from slamnav.rl.seeding import torch_generator
from slamnav.sim.env import NavConfig, NavEnv
from slamnav.sim.odometry import Odometry, wrap

OBS_DIM, ACTION_DIM = 14, 2


def bearing_index(obs_dim: int = OBS_DIM) -> int:
    """Index of the target bearing φ in the observation (eq. 5.1: 10 ranges, d, φ, v, ω)."""
    return obs_dim - 3


def observation_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a − b for observations (…, 14), with the bearing difference wrapped to [−π, π)."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    k = bearing_index(d.shape[-1])
    d[..., k] = wrap(d[..., k])
    return d


def apply_difference(s_sim: np.ndarray, d: np.ndarray) -> np.ndarray:
    """s_sim + d with the bearing wrapped back to [−π, π)."""
    out = np.asarray(s_sim, dtype=np.float64) + d
    k = bearing_index(out.shape[-1])
    out[..., k] = wrap(out[..., k])
    return out


# -- the robot's state, and the training simulator put into it ---------------------------------

@dataclass(frozen=True)
class RobotState:
    """What :class:`SimProbe` needs to reproduce a real step in the training simulator."""

    pose: np.ndarray            # true (x, y, θ)
    velocity: tuple             # body linear velocity, world frame (m/s)
    angular_velocity: float     # rad/s
    odom_pose: np.ndarray       # the odometry's (x, y, θ)
    target: tuple               # (x, y)


def robot_state(env) -> RobotState:
    """The current state of a NavEnv (or RealNavEnv, or a wrapper of either)."""
    u = env.unwrapped
    b = u.world.body
    return RobotState(u.world.pose, tuple(b.velocity), float(b.angular_velocity),
                      u.odometry.pose.copy(), tuple(u.target))


class SimProbe:
    """f_ideal(s, a): one step of the training simulator from a given robot state.

    ``nav`` is the training NavConfig; ``pose_source`` the run's ("true" or "odom"): with
    "odom" the target is seen from the given odometry pose moved by the simulator's exact
    increment (the real robot's pose estimate, advanced by the ideal model).
    """

    def __init__(self, nav: NavConfig, pose_source: str = "true"):
        if pose_source not in ("true", "odom"):
            raise ValueError(f"SimProbe field 'pose_source' must be 'true' or 'odom', got {pose_source!r}")
        self.env = NavEnv(nav)
        self.pose_source = pose_source
        self._odometry = Odometry((0.0, 0.0, 0.0, 0.0))

    def next_observation(self, state: RobotState, action) -> np.ndarray:
        env = self.env
        world = env.world
        world.reset(state.pose)                               # a fresh space: no contacts carried over
        world.body.velocity = state.velocity
        world.body.angular_velocity = state.angular_velocity
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        v_max, w_max = env.config.v_max, env.config.w_max
        v, w = min(max(float(a[0]), 0.0), v_max), min(max(float(a[1]), -w_max), w_max)
        world.step(v, w)
        pose = world.pose
        if self.pose_source == "odom":
            self._odometry.reset(state.odom_pose)
            seen_from = self._odometry.update(state.pose, pose)
        else:
            seen_from = pose
        env.target = state.target
        d, phi = env.target_polar(seen_from)
        ranges = np.minimum(env.lidar.scan(*pose, None), env.config.lidar_max_range)
        return np.concatenate([ranges, [d, phi, v, w]]).astype(np.float32)


# -- the data set D ------------------------------------------------------------------------------

@dataclass
class Transitions:
    """Rows of (s, a, s′_real, s′_sim) and the episode each came from."""

    obs: np.ndarray          # (N, 14)
    action: np.ndarray       # (N, 2), the executed (clipped) action
    next_real: np.ndarray    # (N, 14)
    next_sim: np.ndarray     # (N, 14)
    episode: np.ndarray      # (N,) int

    def __len__(self) -> int:
        return len(self.obs)

    @property
    def inputs(self) -> np.ndarray:
        """x = (s, a), (N, 16)."""
        return np.hstack([self.obs, self.action]).astype(np.float32)

    @property
    def targets(self) -> np.ndarray:
        """y = s′_real − s′_sim (bearing wrapped), (N, 14)."""
        return observation_difference(self.next_real, self.next_sim).astype(np.float32)

    def subset(self, rows) -> "Transitions":
        return Transitions(self.obs[rows], self.action[rows], self.next_real[rows], self.next_sim[rows],
                           self.episode[rows])

    @staticmethod
    def concat(parts: list["Transitions"]) -> "Transitions":
        parts = [p for p in parts if p is not None and len(p)]
        if not parts:
            return Transitions(*(np.zeros((0, k), np.float32) for k in (OBS_DIM, ACTION_DIM, OBS_DIM, OBS_DIM)),
                               np.zeros(0, np.int64))
        return Transitions(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                             ("obs", "action", "next_real", "next_sim", "episode")))

    def arrays(self, prefix: str = "") -> dict:
        return {prefix + f: getattr(self, f) for f in ("obs", "action", "next_real", "next_sim", "episode")}


def collect_transitions(real_env, probe: SimProbe, policy, n: int, rng: np.random.Generator,
                        noise: float = 0.0, first_episode: int = 0) -> Transitions:
    """Drive ``policy(obs) -> action`` on ``real_env`` for ``n`` transitions (episodes to the
    env's own random targets; the last one may be cut short) and probe each in the training
    simulator.

    ``noise`` adds N(0, (noise·h)²) to each action, h = half the action range per dimension
    (0.125 m/s, 1 rad/s), drawn from ``rng``, to widen the states and actions the model sees
    (the thesis runs the policy alone; 0 reproduces that). The first reset is seeded from
    ``rng``, so the data are a function of ``rng``'s state.
    """
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"collect_transitions field 'n' must be a positive integer, got {n!r}")
    if not (isinstance(noise, (int, float)) and noise >= 0):
        raise ValueError(f"collect_transitions field 'noise' must be ≥ 0, got {noise!r}")
    u = real_env.unwrapped
    low, high = u.action_space.low.astype(np.float64), u.action_space.high.astype(np.float64)
    half = (high - low) / 2
    rows = {k: [] for k in ("obs", "action", "next_real", "next_sim", "episode")}
    episode = first_episode
    obs, _ = real_env.reset(seed=int(rng.integers(2**31)))
    while len(rows["obs"]) < n:
        a = np.asarray(policy(obs), dtype=np.float64).reshape(-1)
        if noise > 0:
            a = a + rng.normal(0.0, 1.0, a.shape) * noise * half
        a = np.clip(a, low, high)
        state = robot_state(real_env)
        next_obs, _, term, trunc, _ = real_env.step(a)
        rows["obs"].append(obs)
        rows["action"].append(a)
        rows["next_real"].append(next_obs)
        rows["next_sim"].append(probe.next_observation(state, a))
        rows["episode"].append(episode)
        obs = next_obs
        if term or trunc:
            episode += 1
            obs, _ = real_env.reset()
    return Transitions(*(np.asarray(rows[k], dtype=np.float32) for k in ("obs", "action", "next_real", "next_sim")),
                       np.asarray(rows["episode"], dtype=np.int64))


def split_by_episode(data: Transitions, val_fraction: float,
                     rng: np.random.Generator) -> tuple[Transitions, Transitions]:
    """Whole episodes go to validation, in a random order, each one taken when it brings the
    validation set closer to ``val_fraction`` of the transitions (0.25: the thesis's 3:1) than
    leaving it out would; the rest is training data. No episode is on both sides, so the
    validation share is ``val_fraction`` up to half an episode."""
    if not 0 < val_fraction < 1:
        raise ValueError(f"split field 'val_fraction' must be in (0, 1), got {val_fraction!r}")
    want = val_fraction * len(data)
    val = np.zeros(len(data), dtype=bool)
    taken = 0
    for ep in rng.permutation(np.unique(data.episode)):
        rows = data.episode == ep
        size = int(rows.sum())
        if abs(taken + size - want) < abs(taken - want):
            val |= rows
            taken += size
    return data.subset(~val), data.subset(val)


# -- the network ---------------------------------------------------------------------------------

class DifferenceModel(torch.nn.Module):
    """d(s, a): 16 → 3 × 300 ReLU → 14, linear output, with standardised inputs and outputs
    (see the module docstring). ``seed`` initialises the weights (an explicit torch.Generator)."""

    def __init__(self, obs_dim: int = OBS_DIM, action_dim: int = ACTION_DIM, hidden=(300, 300, 300), seed: int = 0):
        super().__init__()
        self.obs_dim, self.action_dim, self.hidden = int(obs_dim), int(action_dim), tuple(int(h) for h in hidden)
        self.net = QNetwork(self.obs_dim + self.action_dim, self.obs_dim, self.hidden, generator=torch_generator(seed))
        self.register_buffer("x_mean", torch.zeros(self.obs_dim + self.action_dim))
        self.register_buffer("x_std", torch.ones(self.obs_dim + self.action_dim))
        self.register_buffer("y_mean", torch.zeros(self.obs_dim))
        self.register_buffer("y_std", torch.ones(self.obs_dim))
        self.register_buffer("normalised", torch.zeros((), dtype=torch.bool))

    def set_normalisation(self, x: np.ndarray, y: np.ndarray) -> None:
        """μ and σ of inputs and targets. An input with σ < 1e-6 is divided by 1; a target
        with σ < 1e-6 is constant in the data, and the model outputs its mean exactly."""
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(x, dtype=np.float32))
            y = torch.as_tensor(np.asarray(y, dtype=np.float32))
            sx, sy = x.std(dim=0, unbiased=False), y.std(dim=0, unbiased=False)
            self.x_mean.copy_(x.mean(dim=0))
            self.x_std.copy_(torch.where(sx < 1e-6, torch.ones_like(sx), sx))
            self.y_mean.copy_(y.mean(dim=0))
            self.y_std.copy_(torch.where(sy < 1e-6, torch.zeros_like(sy), sy))
            self.normalised.fill_(True)

    def standardise_targets(self, y: torch.Tensor) -> torch.Tensor:
        """ỹ = (y − μ_y)/σ_y (0 for a constant target)."""
        return (y - self.y_mean) / torch.where(self.y_std > 0, self.y_std, torch.ones_like(self.y_std))

    def forward_standardised(self, x: torch.Tensor) -> torch.Tensor:
        """d̃ for raw inputs x = (s, a): the network's output before un-standardising."""
        return self.net((x - self.x_mean) / self.x_std)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.forward_standardised(x) * self.y_std + self.y_mean

    @torch.no_grad()
    def predict(self, obs, action) -> np.ndarray:
        """d(s, a) for one (14,), (2,) pair or batches (N, 14), (N, 2); float64 numpy."""
        s = np.asarray(obs, dtype=np.float32)
        a = np.asarray(action, dtype=np.float32)
        one = s.ndim == 1
        x = torch.from_numpy(np.hstack([s.reshape(-1, self.obs_dim), a.reshape(-1, self.action_dim)]))
        d = self(x).numpy().astype(np.float64)
        return d[0] if one else d

    # plain-tensor checkpoints (torch.load(weights_only=True))
    def checkpoint(self) -> dict:
        return {"obs_dim": self.obs_dim, "action_dim": self.action_dim, "hidden": list(self.hidden),
                "state": self.state_dict()}

    @classmethod
    def from_checkpoint(cls, ckpt: dict) -> "DifferenceModel":
        m = cls(ckpt["obs_dim"], ckpt["action_dim"], tuple(ckpt["hidden"]))
        m.load_state_dict(ckpt["state"])
        return m


def standardised_mse(model: DifferenceModel, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """L of the module docstring for raw inputs x and raw targets y."""
    return torch.mean((model.forward_standardised(x) - model.standardise_targets(y)) ** 2)


def fit(model: DifferenceModel, train: Transitions, val: Transitions, epochs: int, batch_size: int = 64,
        lr: float = 1e-3, rng: np.random.Generator | None = None) -> list[dict]:
    """Train ``model`` on ``train`` (continuing from its current weights), one Adam step per
    mini-batch of a fresh permutation (drawn from ``rng``) per epoch; returns one row per epoch,
    ``{"epoch", "train_loss", "val_loss"}`` (standardised MSE: the mean over the epoch's batches,
    and over the whole validation set after the epoch), and leaves the model at the epoch with
    the lowest validation loss. Normalisation is set from ``train`` if it was not set before."""
    if len(train) == 0 or len(val) == 0:
        raise ValueError("fit needs non-empty training and validation sets")
    for name, v in (("epochs", epochs), ("batch_size", batch_size)):
        if not (isinstance(v, int) and v >= 1):
            raise ValueError(f"difference model field '{name}' must be a positive integer, got {v!r}")
    rng = rng if rng is not None else np.random.default_rng(0)
    if not bool(model.normalised):
        model.set_normalisation(train.inputs, train.targets)
    xt, yt = torch.from_numpy(train.inputs), torch.from_numpy(train.targets)
    xv, yv = torch.from_numpy(val.inputs), torch.from_numpy(val.targets)
    opt = torch.optim.Adam(model.net.parameters(), lr=lr, fused=True)
    with torch.no_grad():
        best, best_state = standardised_mse(model, xv, yv).item(), copy.deepcopy(model.state_dict())
    rows = []
    for epoch in range(1, epochs + 1):
        perm = torch.from_numpy(rng.permutation(len(train)))
        total, batches = 0.0, 0
        for start in range(0, len(train), batch_size):
            idx = perm[start:start + batch_size]
            loss = standardised_mse(model, xt[idx], yt[idx])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += loss.item()
            batches += 1
        with torch.no_grad():
            v = standardised_mse(model, xv, yv).item()
        rows.append({"epoch": epoch, "train_loss": total / batches, "val_loss": v})
        if v < best:
            best, best_state = v, copy.deepcopy(model.state_dict())
    model.load_state_dict(best_state)
    return rows


def prediction_errors(model: DifferenceModel | None, data: Transitions) -> dict:
    """How well s′_sim (and, with a model, s′_sim + d(s, a)) predicts s′_real on ``data``:
    mean squared error per component (bearing differences wrapped), over all 14 components,
    the 10 ranges and the target's (d, φ); ``reduction`` = 1 − mse_corrected / mse_sim."""
    def groups(err):
        n = data.obs.shape[1]
        return {"all": float(np.mean(err ** 2)), "ranges": float(np.mean(err[:, :n - 4] ** 2)),
                "target": float(np.mean(err[:, n - 4:n - 2] ** 2))}
    err_sim = observation_difference(data.next_real, data.next_sim)
    out = {"n": len(data), "mse_sim": groups(err_sim)}
    if model is not None:
        corrected = apply_difference(data.next_sim, model.predict(data.obs, data.action))
        out["mse_corrected"] = groups(observation_difference(data.next_real, corrected))
        out["reduction"] = {k: (1.0 - out["mse_corrected"][k] / out["mse_sim"][k]) if out["mse_sim"][k] > 0
                            else math.nan for k in out["mse_sim"]}
    return out


def save_model(model: DifferenceModel, path: str | Path) -> Path:
    return save_checkpoint(model.checkpoint(), path)


def load_model(path: str | Path) -> DifferenceModel:
    return DifferenceModel.from_checkpoint(load_checkpoint(path))
