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

    [env]                         # any field of slamnav.sim.NavConfig (layout, max_steps, random_start, …)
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
    refresh_min_cells = 10        # … and the reward's map is rebuilt once this many cells changed
    refresh_every = 0             # or rebuild every N steps regardless (0: off)
    options = {}                  # RBPF options (slamnav.slam.RBPFOptions fields)

    [agent]                       # any field of slamnav.rl.DDPGConfig (hidden, actor_lr, noise, …)

    [evaluation]
    targets = 100
    seed = 2024
    max_steps = 400

``--set key=value`` overrides (``slamnav train CONFIG --set …``) take dotted paths
(``agent.actor_lr=1e-4``, ``env.random_start=true``) and the short aliases of :data:`ALIASES`.
A bad value raises :class:`ConfigError` naming the field; the CLI turns it into exit code 2.
SLAM runs when the map term or the SLAM pose source needs it.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

#: Short ``--set`` keys and the dotted field each stands for.
ALIASES = {
    "episodes": "episodes", "seed": "seed", "env": "env.layout", "layout": "env.layout",
    "reward": "reward.name", "map_term": "reward.map_term", "pose_source": "pose_source",
    "noise": "agent.noise", "random_start": "env.random_start", "max_steps": "env.max_steps",
    "target": "target", "name": "name",
}


class ConfigError(ValueError):
    """A configuration value is wrong; the message names the field."""


@dataclass(frozen=True)
class RewardSection:
    name: str = "exp"
    map_term: bool = False
    params: dict = field(default_factory=dict)
    map_weight: float = 1.0
    certainty: str = "geometric"


@dataclass(frozen=True)
class SlamSection:
    resolution: float = 0.05
    n_particles: int = 30
    refresh_threshold: float = 0.25
    refresh_min_cells: int = 10
    refresh_every: int = 0
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class EvalSection:
    targets: int = 100
    seed: int = 2024
    max_steps: int = 400


@dataclass(frozen=True)
class TrainConfig:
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
    env: dict = field(default_factory=lambda: {"layout": "env1"})
    reward: RewardSection = field(default_factory=RewardSection)
    slam: SlamSection = field(default_factory=SlamSection)
    agent: dict = field(default_factory=dict)
    evaluation: EvalSection = field(default_factory=EvalSection)

    @property
    def uses_slam(self) -> bool:
        return self.reward.map_term or self.pose_source == "slam"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


_SECTIONS = {"reward": RewardSection, "slam": SlamSection, "evaluation": EvalSection}


def _check_type(path: str, value, default):
    """Values must have the type of the field's default (ints may stand for floats)."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    elif isinstance(default, str):
        ok = isinstance(value, str)
    elif isinstance(default, dict):
        ok = isinstance(value, dict)
    else:
        ok = True
    if not ok:
        raise ConfigError(f"config field '{path}': expected {type(default).__name__}, got {value!r}")
    return value


def _build(cls, data: dict, prefix: str):
    defaults = cls()
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ConfigError(f"unknown config field(s) {sorted(prefix + k for k in unknown)}; "
                          f"known: {sorted(prefix + n for n in names)}")
    kwargs = {}
    for k, v in data.items():
        default = getattr(defaults, k)
        if k in _SECTIONS and prefix == "":
            if not isinstance(v, dict):
                raise ConfigError(f"config field '{k}': expected a table")
            kwargs[k] = _build(_SECTIONS[k], v, f"{k}.")
        else:
            kwargs[k] = _check_type(prefix + k, v, default)
    return cls(**kwargs)


def validate(cfg: TrainConfig) -> TrainConfig:
    """Check every value, including those validated by the components (NavConfig, DDPGConfig,
    RBPF options), so a bad config fails before a run directory is touched."""
    from slamnav.rl.ddpg import DDPGConfig
    from slamnav.sim.env import NavConfig

    def need(cond, fld, why):
        if not cond:
            raise ConfigError(f"config field '{fld}': {why}, got {_get(cfg, fld)!r}")

    need(cfg.episodes >= 1, "episodes", "must be ≥ 1")
    need(cfg.seed >= 0, "seed", "must be ≥ 0")
    need(cfg.pose_source in ("true", "odom", "slam"), "pose_source", "must be 'true', 'odom' or 'slam'")
    need(cfg.warmup_steps >= 0, "warmup_steps", "must be ≥ 0")
    for k in ("checkpoint_every", "q_log_every", "success_window", "torch_threads"):
        need(getattr(cfg, k) >= 1, k, "must be ≥ 1")
    need(cfg.reward.name in ("exp", "diff"), "reward.name", "must be 'exp' or 'diff'")
    need(cfg.reward.certainty in ("geometric", "literal"), "reward.certainty", "must be 'geometric' or 'literal'")
    need(cfg.reward.map_weight >= 0, "reward.map_weight", "must be ≥ 0")
    need(cfg.slam.resolution > 0, "slam.resolution", "must be > 0")
    need(cfg.slam.n_particles >= 1, "slam.n_particles", "must be ≥ 1")
    need(0 < cfg.slam.refresh_threshold < 1, "slam.refresh_threshold", "must be in (0, 1)")
    need(cfg.slam.refresh_min_cells >= 1, "slam.refresh_min_cells", "must be ≥ 1")
    need(cfg.slam.refresh_every >= 0, "slam.refresh_every", "must be ≥ 0")
    need(cfg.evaluation.targets >= 1, "evaluation.targets", "must be ≥ 1")
    need(cfg.evaluation.max_steps >= 1, "evaluation.max_steps", "must be ≥ 1")
    try:
        nav = NavConfig().replace(**{k: tuple(v) if isinstance(v, list) else v for k, v in cfg.env.items()})
    except (ValueError, TypeError) as e:
        raise ConfigError(f"config table 'env': {e}") from None
    if cfg.target:
        from slamnav.sim.layout import load_layout
        lay = load_layout(nav.layout)
        need(cfg.target in lay.targets, "target", f"must be one of layout {lay.name!r}'s targets {sorted(lay.targets)}")
    try:
        DDPGConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in cfg.agent.items()})
    except (ValueError, TypeError) as e:
        raise ConfigError(f"config table 'agent': {e}") from None
    try:
        from slamnav.rewards import make_reward
        make_reward(cfg.reward.name, **cfg.reward.params)
    except (ValueError, TypeError) as e:
        raise ConfigError(f"config table 'reward.params': {e}") from None
    if cfg.uses_slam:
        try:
            from slamnav.slam.rbpf import RBPFOptions
            RBPFOptions(**cfg.slam.options)
        except (ValueError, TypeError) as e:
            raise ConfigError(f"config table 'slam.options': {e}") from None
    return cfg


def _get(cfg, dotted: str):
    obj = cfg
    for part in dotted.split("."):
        obj = obj.get(part) if isinstance(obj, dict) else getattr(obj, part, None)
    return obj


def from_dict(data: dict) -> TrainConfig:
    return validate(_build(TrainConfig, data, ""))


def parse_value(text: str):
    """A ``--set`` value as TOML (``3``, ``1e-4``, ``true``, ``[256, 256]``, ``"env2"``); a bare
    word that is not TOML is taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``key=value`` strings to a config dict (a deep copy is returned)."""
    import copy
    data = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        key = ALIASES.get(key.strip(), key.strip())
        parts = key.split(".")
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {key}: '{p}' is not a table")
        value = parse_value(text.strip())
        if isinstance(_default_for(parts), str) and not isinstance(value, str):
            value = text.strip()                       # e.g. pose_source=true stays the word "true"
        node[parts[-1]] = value
    return data


def _default_for(parts: list[str]):
    """The default value of a dotted config field (None when unknown)."""
    from slamnav.rl.ddpg import DDPGConfig
    from slamnav.sim.env import NavConfig
    roots = {"env": NavConfig(), "agent": DDPGConfig(), **{k: c() for k, c in _SECTIONS.items()}}
    obj = roots.get(parts[0], TrainConfig()) if len(parts) > 1 else TrainConfig()
    return getattr(obj, parts[-1], None)


def shipped_configs() -> list[str]:
    from importlib import resources
    return sorted(p.name[:-5] for p in (resources.files("slamnav") / "configs").iterdir() if p.name.endswith(".toml"))


def resolve_config_path(path) -> Path:
    """A config file path, or the name of a config shipped in ``slamnav/configs``."""
    p = Path(path)
    if p.exists() or str(path).endswith(".toml"):
        return p
    from importlib import resources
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
        try:
            data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise ConfigError(f"config file {path} not found") from None
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"config file {path} is not valid TOML: {e}") from None
    return from_dict(apply_overrides(data, list(overrides)))


def to_toml(cfg: TrainConfig) -> str:
    """The resolved config as TOML (``config.toml`` of a run directory)."""
    import tomli_w

    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items() if v is not None}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    return tomli_w.dumps(clean(cfg.to_dict()))


def help_keys() -> str:
    """The ``--set`` keys, for ``slamnav train --help``."""
    lines = ["short keys: " + ", ".join(f"{k} (= {v})" if k != v else k for k, v in ALIASES.items())]
    top = [f.name for f in dataclasses.fields(TrainConfig) if f.name not in ("env", "agent", *_SECTIONS)]
    lines.append("top level: " + ", ".join(top))
    for sec, cls in _SECTIONS.items():
        lines.append(f"{sec}.: " + ", ".join(f.name for f in dataclasses.fields(cls)))
    from slamnav.rl.ddpg import DDPGConfig
    from slamnav.sim.env import NavConfig
    lines.append("env.: " + ", ".join(f.name for f in dataclasses.fields(NavConfig)))
    lines.append("agent.: " + ", ".join(f.name for f in dataclasses.fields(DDPGConfig)))
    return "\n".join(lines)
