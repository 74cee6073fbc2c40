"""Training configurations: TOML in, a validated frozen :class:`TrainConfig` out.

A config file has top-level keys and four tables::

    name = "exp2-env1-exp-slam"
    seed = 0
    episodes = 2000
    pose_source = "slam"          # "true" | "odom" | "slam": where the target's polar coordinates come from
    target = ""                   # a named target of the layout (e.g. "exp1"), or "" for random targets
    warmup_steps = 1000           # uniformly random actions before the first update
    checkpoint_every = 50         # episodes
    q_log_every = 1000            # steps per row of q_values.csv
    success_window = 200          # episodes per row of success_ratio.csv (Tables 7.1–7.3)
    torch_threads = 1
    init_from = ""                # a run directory whose trained actor and critic start this run

    [env]                         # any field of slamnav.sim.config.NavConfig (layout, max_steps, …)
                                  # but pose_source: a training config has only the top-level one
    layout = "env1"

    [reward]
    name = "exp"                  # "exp" (eq. 5.6/5.7) | "diff" (eq. 5.8–5.10)
    map_term = true               # add eq. 5.11 (needs SLAM)
    params = {}                   # constants of the reward (gamma, r_reached, lambda_g, …)
    map_weight = 1.0
    certainty = "geometric"       # | "literal"

    [slam]
    resolution = 0.05
    n_particles = 30
    refresh_threshold = 0.25      # a cell "changed" when its probability moved by more than this …
    # refresh_min_cells           # … and the reward's map is rebuilt once this many cells changed
                                  #   (unset: the cells of 250 cm², REFRESH_MIN_AREA: 10 at 5 cm, 250 at 1 cm)
    refresh_every = 0             # or rebuild every N steps regardless (0: off)
    options = {}                  # RBPF options (slamnav.slam.options.RBPFOptions fields)

    [agent]                       # any field of slamnav.rl.config.DDPGConfig (hidden, actor_lr, noise, …)

    [evaluation]
    targets = 100
    seed = 2024
    max_steps = 400

``--set key=value`` overrides (``slamnav train CONFIG --set …``) take dotted paths
(``agent.actor_lr=1e-4``, ``env.random_start=true``) and the short aliases of :data:`ALIASES`.
A bad value raises :class:`ConfigError` naming the field; the CLI turns it into exit code 2.
SLAM runs when the map term or the SLAM pose source needs it.

Every table is a typed, frozen dataclass: ``cfg.env`` a :class:`~slamnav.sim.config.NavConfig`,
``cfg.agent`` a :class:`~slamnav.rl.config.DDPGConfig`, ``cfg.slam.options`` a
:class:`~slamnav.slam.options.RBPFOptions`. Those live in light modules (standard library,
numpy, :mod:`slamnav.validation`), so loading and validating a config imports none of torch,
numba, pymunk or OpenCV. :func:`to_toml` writes the resolved config in full.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import tomli_w

from slamnav.rewards import make_reward
from slamnav.rl.config import DDPGConfig
from slamnav.sim.config import NavConfig
from slamnav.sim.layout import Layout, LayoutError, load_layout
from slamnav.slam.options import RBPFOptions
from slamnav.validation import (ConfigError, apply_set, between, build, check, field_names, ge, gt, one_of, parse_value,
                                read_toml)

__all__ = ["ALIASES", "ConfigError", "TrainConfig", "RewardSection", "SlamSection", "EvalSection",
           "load_config", "from_dict", "validate", "apply_overrides", "parse_value", "to_toml", "config_differences"]

#: Short ``--set`` keys and the dotted field each stands for.
ALIASES = {
    "episodes": "episodes", "seed": "seed", "env": "env.layout", "layout": "env.layout",
    "reward": "reward.name", "map_term": "reward.map_term", "pose_source": "pose_source",
    "noise": "agent.noise", "random_start": "env.random_start", "max_steps": "env.max_steps",
    "target": "target", "name": "name",
}


@dataclass(frozen=True)
class RewardSection:
    config_name = "config"
    name: str = "exp"
    map_term: bool = False
    params: dict = field(default_factory=dict)
    map_weight: float = 1.0
    certainty: str = "geometric"

    def __post_init__(self):
        check(self, name=one_of("exp", "diff"), map_weight=ge(0), certainty=one_of("geometric", "literal"))


#: The map area (m²) whose cells must change before the reward's map is rebuilt, when
#: ``slam.refresh_min_cells`` is not set: 10 cells of 5 cm (the campaign's setting), 250 of 1 cm.
REFRESH_MIN_AREA = 0.025


@dataclass(frozen=True)
class SlamSection:
    """The ``[slam]`` table. ``refresh_min_cells`` left unset (None) becomes the number of
    cells that cover :data:`REFRESH_MIN_AREA` on this grid, so that the reward's map is rebuilt
    after the same area of change at any resolution (a count of cells would mean 25 × less
    area at 1 cm than at 5 cm); the resolved config records the number."""

    config_name = "config"
    resolution: float = 0.05
    n_particles: int = 30
    refresh_threshold: float = 0.25
    refresh_min_cells: int | None = None
    refresh_every: int = 0
    options: RBPFOptions = field(default_factory=RBPFOptions)

    def __post_init__(self):
        check(self, resolution=gt(0))
        if self.refresh_min_cells is None:
            object.__setattr__(self, "refresh_min_cells", max(1, round(REFRESH_MIN_AREA / self.resolution ** 2)))
        check(self, n_particles=ge(1), refresh_threshold=between(0, 1, True, True),
              refresh_min_cells=ge(1), refresh_every=ge(0))


@dataclass(frozen=True)
class EvalSection:
    config_name = "config"
    targets: int = 100
    seed: int = 2024
    max_steps: int = 400

    def __post_init__(self):
        check(self, targets=ge(1), seed=ge(0), max_steps=ge(1))


@dataclass(frozen=True)
class TrainConfig:
    config_name = "config"
    name: str = "run"
    seed: int = 0
    episodes: int = 2000
    pose_source: str = "slam"
    target: str = ""
    warmup_steps: int = 1000
    checkpoint_every: int = 50
    q_log_every: int = 1000
    success_window: int = 200
    torch_threads: int = 1
    init_from: str = ""
    env: NavConfig = field(default_factory=NavConfig)
    reward: RewardSection = field(default_factory=RewardSection)
    slam: SlamSection = field(default_factory=SlamSection)
    agent: DDPGConfig = field(default_factory=DDPGConfig)
    evaluation: EvalSection = field(default_factory=EvalSection)

    def __post_init__(self):
        check(self, episodes=ge(1), seed=ge(0), pose_source=one_of("true", "odom", "slam"),
              warmup_steps=ge(0), checkpoint_every=ge(1), q_log_every=ge(1), success_window=ge(1),
              torch_threads=ge(1))
        if self.env.pose_source != NavConfig.pose_source:      # one pose_source: the top-level one
            _not_a_training_setting(self.env.pose_source)

    @property
    def uses_slam(self) -> bool:
        return self.reward.map_term or self.pose_source == "slam"

    def to_dict(self) -> dict:
        """The config as nested dicts (the form :func:`to_toml` writes); ``env.pose_source``,
        which a training config never sets, is left out."""
        d = dataclasses.asdict(self)
        del d["env"]["pose_source"]
        return d


def _not_a_training_setting(value):
    raise ConfigError.bad("env.pose_source", "is not a training setting; set the top-level "
                          "pose_source ('true', 'odom' or 'slam')", value, "config")


_SECTIONS = {"reward": RewardSection, "slam": SlamSection, "evaluation": EvalSection}


def validate(cfg: TrainConfig) -> TrainConfig:
    """The checks between fields and against other modules (the target is one of the layout's;
    the reward's constants fit the reward), so a bad config fails before a run directory is
    touched. Field types and ranges were checked when ``cfg`` was built."""
    layout = cfg.env.layout
    try:
        lay = layout if isinstance(layout, Layout) else load_layout(layout)
    except LayoutError as e:
        raise ConfigError.bad("env.layout", f"is not a layout ({e})", layout) from None
    if cfg.target:
        if cfg.target not in lay.targets:
            raise ConfigError.bad("target", f"must be one of layout {lay.name!r}'s targets {sorted(lay.targets)}",
                                  cfg.target)
    try:
        make_reward(cfg.reward.name, **cfg.reward.params)
    except ConfigError as e:
        raise e.under("reward.params", "config") from None
    return cfg


def from_dict(data: dict) -> TrainConfig:
    """A validated :class:`TrainConfig` from a dict of TOML tables."""
    env = data.get("env")
    if isinstance(env, dict) and "pose_source" in env:     # even where it names NavConfig's default
        _not_a_training_setting(env["pose_source"])
    return validate(build(TrainConfig, data))


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``key=value`` strings (dotted keys or :data:`ALIASES`) to a copy of a config dict."""
    return apply_set(data, overrides, TrainConfig, ALIASES)


def shipped_configs() -> list[str]:
    return sorted(p.name[:-5] for p in (resources.files("slamnav") / "configs").iterdir() if p.name.endswith(".toml"))


def resolve_config_path(path) -> Path:
    """A config file path, or the name of a config shipped in ``slamnav/configs``."""
    p = Path(path)
    if p.exists() or str(path).endswith(".toml"):
        return p
    shipped = Path(str(resources.files("slamnav") / "configs" / f"{path}.toml"))
    if shipped.exists():
        return shipped
    raise ConfigError(f"config {str(path)!r} not found; shipped configs: {shipped_configs()}")


def load_config(path: str | Path | None = None, overrides: list[str] = ()) -> TrainConfig:
    """Read a TOML config (or start from the defaults when ``path`` is None), apply ``--set``
    overrides, validate."""
    data = {}
    if path is not None:
        path = resolve_config_path(path)
        data = read_toml(path, what="config file")
    return from_dict(apply_overrides(data, list(overrides)))


def to_toml(cfg: TrainConfig) -> str:
    """The resolved config as TOML (``config.toml`` of a run directory)."""
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items() if v is not None}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    return tomli_w.dumps(clean(cfg.to_dict()))


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out |= _flat(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = list(v) if isinstance(v, tuple) else v
    return out


def config_differences(old: TrainConfig, new: TrainConfig) -> dict:
    """``{dotted field: (old value, new value)}`` for every field that differs."""
    a, b = _flat(old.to_dict()), _flat(new.to_dict())
    missing = "(unset)"
    return {k: (a.get(k, missing), b.get(k, missing)) for k in sorted(set(a) | set(b))
            if a.get(k, missing) != b.get(k, missing)}


def help_keys() -> str:
    """The ``--set`` keys, for ``slamnav train --help`` (imports neither the simulator nor torch)."""
    lines = ["short keys: " + ", ".join(f"{k} (= {v})" if k != v else k for k, v in ALIASES.items())]
    fields = {f.name: f for f in dataclasses.fields(TrainConfig)}
    top = [n for n in fields if n not in ("env", "agent", *_SECTIONS)]
    lines.append("top level: " + ", ".join(top))
    for sec, cls in _SECTIONS.items():
        lines.append(f"{sec}.: " + ", ".join(field_names(cls)))
    env = [n for n in field_names(NavConfig) if n != "pose_source"]
    lines.append("env.: " + ", ".join(env) + "   (pose_source is the top-level one)")
    lines.append("agent.: " + ", ".join(field_names(DDPGConfig)))
    return "\n".join(lines)
