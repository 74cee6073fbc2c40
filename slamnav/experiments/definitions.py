"""The thesis's experiments as data: arms (configs) per experiment, and profiles (sizes).

Every arm is the shipped ``thesis`` config plus ``--set`` overrides; a profile only changes
sizes (episodes, step limits, seeds, evaluation targets, network width, filter size), never
the logic, so a ``tiny`` test run exercises exactly the code a ``full`` run does.

======  ===========================================================================  =======
exp     arms                                                                         thesis
======  ===========================================================================  =======
exp1    one fixed target 0.5 m behind env1's frontal obstacle; r_exp without / with   §7.1
        the map term
exp2    env1: r_exp, r_diff, each without / with the map term; env2: r_exp without   §7.2
        / with the map term; then the 100-target evaluation
exp3    env1 with the best reward (r_exp + map) from fixed vs random start poses,     §7.3
        transferred to env2; the random-start policy fine-tuned 300 episodes on env2;
        env2 from scratch; the waypoint tour for standard vs combined policies
exp4    OU action noise vs adaptive parameter noise (r_exp + map, env1)              §7.4
======  ===========================================================================  =======

"Standard RL" arms use no map term and take the target's polar coordinates from the true
pose; the thesis's "RL & SLAM" arms localise with the RBPF and add the map term (§6.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from slamnav.validation import between, check, each, ge, one_of

STANDARD = ["map_term=false", "pose_source=true"]
COMBINED = ["map_term=true", "pose_source=slam"]


@dataclass(frozen=True)
class Arm:
    """One configuration of an experiment. ``init_from`` names the arm (same seed) whose
    trained policy initialises this one; ``evaluate_on`` lists extra layouts to evaluate on
    (transfer); ``tour`` runs the waypoint tour."""

    name: str
    overrides: tuple[str, ...]
    init_from: str | None = None
    evaluate_on: tuple[str, ...] = ()
    tour: bool = False
    episodes_scale: float = 1.0        # fraction of the profile's episodes (fine-tuning: 300 / 2000)

    def __post_init__(self):
        check(self, episodes_scale=between(0, 1, lo_open=True))


@dataclass(frozen=True)
class Experiment:
    """``learned_on`` is what the per-seed table's "learned" reads: ``"evaluation"`` (the
    noise-free evaluation's success) or ``"training"`` (the last training window's success; exp1,
    whose training task is one fixed target while its evaluation is the 100 random targets, a
    generalisation test the thesis does not run)."""
    name: str
    title: str
    section: str
    arms: tuple[Arm, ...]
    learned_on: str = "evaluation"

    def __post_init__(self):
        check(self, learned_on=one_of("evaluation", "training"))

    def arm(self, name: str) -> Arm:
        for a in self.arms:
            if a.name == name:
                return a
        raise KeyError(f"experiment {self.name} has no arm {name!r}; arms: {[a.name for a in self.arms]}")

    def stages(self) -> list[list[Arm]]:
        """Arms grouped so that every arm comes after the arm it is initialised from."""
        done, stages, left = set(), [], list(self.arms)
        while left:
            ready = [a for a in left if a.init_from is None or a.init_from in done]
            if not ready:
                raise ValueError(f"experiment {self.name}: circular init_from")
            stages.append(ready)
            done |= {a.name for a in ready}
            left = [a for a in left if a.name not in done]
        return stages


EXPERIMENTS = {
    "exp1": Experiment("exp1", "One fixed target behind the frontal obstacle", "§6.2.1, §7.1", (
        Arm("standard", (*STANDARD, "reward=exp", "target=exp1")),
        Arm("combined", (*COMBINED, "reward=exp", "target=exp1")),
    ), learned_on="training"),
    "exp2": Experiment("exp2", "Four reward functions, random targets", "§6.2.2, §7.2", (
        Arm("env1-exp", (*STANDARD, "reward=exp", "env=env1")),
        Arm("env1-exp-map", (*COMBINED, "reward=exp", "env=env1")),
        Arm("env1-diff", (*STANDARD, "reward=diff", "env=env1")),
        Arm("env1-diff-map", (*COMBINED, "reward=diff", "env=env1")),
        Arm("env2-exp", (*STANDARD, "reward=exp", "env=env2")),
        Arm("env2-exp-map", (*COMBINED, "reward=exp", "env=env2")),
    )),
    "exp3": Experiment("exp3", "Transfer from Env-1 to Env-2, and the waypoint tour", "§6.2.3, §7.3", (
        Arm("env1-fixed", (*COMBINED, "reward=exp", "env=env1", "random_start=false"), evaluate_on=("env2",)),
        Arm("env1-random", (*COMBINED, "reward=exp", "env=env1", "random_start=true"), evaluate_on=("env2",),
            tour=True),
        Arm("env1-random-standard", (*STANDARD, "reward=exp", "env=env1", "random_start=true"), tour=True),
        Arm("env2-finetune", (*COMBINED, "reward=exp", "env=env2", "random_start=true", "warmup_steps=0"),
            init_from="env1-random", episodes_scale=0.15),
        Arm("env2-scratch", (*COMBINED, "reward=exp", "env=env2", "random_start=true")),
    )),
    "exp4": Experiment("exp4", "Action-space (OU) vs parameter-space noise", "§6.2.4, §7.4", (
        Arm("ou", (*COMBINED, "reward=exp", "env=env1", "noise=ou")),
        Arm("param", (*COMBINED, "reward=exp", "env=env1", "noise=param", "agent.actor_norm=layer")),
    )),
}


@dataclass(frozen=True)
class Profile:
    """Sizes only. ``overrides`` apply to every arm; ``seeds`` is the default seed list;
    ``window`` the episodes per success-ratio row (Tables 7.1–7.5: 200); ``converge`` the
    rolling window of the convergence criterion (see :mod:`slamnav.experiments.metrics`)."""

    name: str
    seeds: tuple[int, ...]
    episodes: int
    window: int
    converge: int
    overrides: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self):
        check(self, seeds=each(ge(0)), episodes=ge(1), window=ge(1), converge=ge(1))


PROFILES = {
    # the thesis's scale: 2000 episodes of ≤ 1000 steps, 3 × 512 networks, 30 particles, 10 seeds
    "full": Profile("full", tuple(range(10)), 2000, 200, 50, ()),
    # minutes on a laptop: every experiment end to end, small networks, short episodes; the sizes
    # of the shipped ``quick`` config (slamnav/configs/quick.toml), so "quick" means one thing
    "quick": Profile("quick", (0, 1), 40, 10, 10, (
        "env.max_steps=150", "warmup_steps=300", "checkpoint_every=10", "q_log_every=250",
        "agent.hidden=[64, 64, 64]", "agent.buffer_size=20000", "slam.n_particles=8",
        "evaluation.targets=10", "evaluation.max_steps=150")),
    # hours on 2 cores: every claim tested over 5 seeds (sizing: MEDIUM_SIZING below)
    "medium": Profile("medium", tuple(range(5)), 1000, 200, 50, (
        "env.max_steps=300", "warmup_steps=200", "checkpoint_every=50", "q_log_every=1000",
        "agent.hidden=[128, 128, 128]", "agent.buffer_size=20000", "slam.n_particles=30",
        "evaluation.targets=100", "evaluation.max_steps=400")),
    # seconds: the test suite's end-to-end check of every experiment
    "tiny": Profile("tiny", (0, 1), 4, 2, 2, (
        "env.max_steps=30", "warmup_steps=20", "checkpoint_every=2", "q_log_every=20",
        "agent.hidden=[16, 16, 16]", "agent.batch_size=16", "agent.buffer_size=2000",
        "slam.n_particles=3", "evaluation.targets=3", "evaluation.max_steps=30")),
}


MEDIUM_SIZING = """The ``medium`` profile: every experiment (exp1–exp4, then the sim-to-real of §7.5) in
at most 12 h of wall time on 2 cores (``--workers 2``), exp2 alone in at most 4 h, 5 seeds.

What is kept, because a claim depends on it: the 200-episode success windows of Tables
7.1–7.5 (five rows: 200 … 1000 episodes); the evaluation protocol (100 fixed targets, at most
400 steps, noise off); 30 particles; exp3's fine-tuning as the same fraction of the budget
(0.15: 150 of 1000, the thesis's 300 of 2000). 1000 episodes reach past the ≈ 700 episodes
after which the thesis's Fig. 7.1 shows the map term's advantage.

What is scaled, and why: networks 3 × 128 instead of 3 × 512 (an update costs 1.9 ms
instead of 13 ms on this machine); episodes end after 300 steps instead of 1000 (a policy
that stands still costs the full limit every episode); the warm-up (200 steps) and replay
(20 000) of the probes that learned the task in 300 episodes (``results/diagnosis/``; one
probe with the thesis's 1000 / 10⁵ reached 5 targets in 300 episodes, a run that was not kept).

Measured, end to end (the first medium campaign, on this 2-core machine with ``--workers 2``;
each run's training clock is ``wall_s`` in ``results/medium/EXPERIMENT/summary.json``, and the
coverage table at the end of ``results/medium/summary.md`` turns them into the time the missing
runs need). A run on the true pose takes 3–4 min when it learns (≈ 90 000–110 000 steps) and
7–15 min when it stands still (≈ 235 000 steps: most episodes run to the 300-step limit); with
the RBPF in the loop 5–12 min when it learns and 24–42 min when it stands still (SLAM on every
step, while a second run and other jobs share the cores). exp2's 30 runs took 2 h 22 min
of wall time while the sim-to-real (one more process, 56 min for its 5 seeds) and a CI run
shared the machine for part of it: inside the 4 h target. The earlier extrapolation from per-step costs
(≈ 3.4 h for exp2, ≈ 9.5 h for exp1–exp4) was pessimistic because most runs that learn end
their episodes early (≈ 90 000 steps per run, not 150 000). The other experiments, timed the
same way: exp1 45 min (10 runs), exp4 41 min (10 runs; the parameter-noise runs took 6 min
each, less than the OU arm's 9), exp3 1 h 15 min (25 runs, with its Env-2 evaluations and
tours); with the sim-to-real, about 6 h for the whole campaign, half the 12 h target.
"""


#: the sim-to-real of §7.5 transfers this (experiment, arm)'s policy, seed K for seed K
#: (:mod:`slamnav.experiments.sim2real_sweep` says why this arm)
SIM2REAL_SOURCE = ("exp2", "env1-exp-map")
#: M, the policy updates of Algorithm 9 (§7.5: three)
SIM2REAL_ITERATIONS = 3


def arm_overrides(arm: Arm, profile: Profile, seed: int, name: str) -> list[str]:
    """The full ``--set`` list of one (arm, seed) run under ``profile``."""
    episodes = max(1, round(profile.episodes * arm.episodes_scale))
    return [*profile.overrides, *arm.overrides, f"episodes={episodes}", f"seed={seed}",
            f"success_window={profile.window}", f'name="{name}"']


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,5"`` or ``"2"`` → a list of seeds."""
    seeds = []
    for part in str(text).split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-", 1)
            if not (a.isdigit() and b.isdigit()) or int(b) < int(a):
                raise ValueError(f"--seeds: bad range {part!r} (use e.g. 0-9)")
            seeds += list(range(int(a), int(b) + 1))
        elif part.isdigit():
            seeds.append(int(part))
        else:
            raise ValueError(f"--seeds: {part!r} is not a seed (use e.g. 0-9 or 0,3,5)")
    return sorted(set(seeds))
