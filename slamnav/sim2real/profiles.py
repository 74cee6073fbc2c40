"""The sizes of the sim-to-real procedure (:class:`Sim2RealConfig`) and its named profiles.

Kept apart from :mod:`slamnav.sim2real.algorithm9` (which imports torch) so that
``slamnav sim2real --help`` can list them without importing torch.
"""

from __future__ import annotations

from dataclasses import dataclass

from slamnav.validation import all_of, between, check, each, ge, gt, size


@dataclass(frozen=True)
class Sim2RealConfig:
    """Sizes of the procedure. Thesis values (§6.3.1.1): 2000 transitions per iteration, a 3:1
    split, a 3 × 300 network. Ours, not the thesis's: the epochs, batch and learning rate of
    the difference model, the fine-tuning episodes per iteration (§7.3 fine-tunes a transferred
    policy for 300 episodes; we use the same), the collection noise (see
    :func:`~slamnav.sim2real.difference.collect_transitions`). ``eval_targets``/``eval_max_steps``
    0 take the run's ``evaluation.targets``/``evaluation.max_steps``. ``finetune_noise_scale``
    multiplies the run's OU/Gaussian ``agent.noise_sigma`` while fine-tuning (1: the run's own
    exploration, as the thesis's "learn a new policy" reads; 0: none; parameter noise is left
    as it is)."""

    transitions: int = 2000
    val_fraction: float = 0.25
    epochs: int = 150
    batch_size: int = 64
    lr: float = 1e-3
    hidden: tuple[int, ...] = (300, 300, 300)
    finetune_episodes: int = 300
    eval_targets: int = 0
    eval_max_steps: int = 0
    collect_noise: float = 0.1
    finetune_noise_scale: float = 1.0
    seed: int = 0

    def __post_init__(self):
        check(self, transitions=ge(8), val_fraction=between(0, 1, True, True), epochs=ge(1),
              batch_size=ge(1), lr=gt(0), hidden=all_of(size(lo=1), each(ge(1))), finetune_episodes=ge(1),
              eval_targets=ge(0), eval_max_steps=ge(0), collect_noise=ge(0), finetune_noise_scale=ge(0), seed=ge(0))


MEDIUM_SIZING = """The ``medium`` profile: the sim-to-real of §7.5 in the medium campaign
(``slamnav reproduce sim2real --profile medium``: 5 seeds, M = 3 iterations each, on the medium
exp2 ``env1-exp-map`` policies), sized to take at most ~1 h of wall time on 2 cores.

The thesis's (§6.3.1.1, §7.5): 2000 transitions per iteration, the 3:1 split, the 3 × 300 ReLU
network, M = 3. Ours to size, since the thesis does not say: 150 epochs, batch 64, lr 1e-3 of the
difference model; 300 fine-tuning episodes per iteration (the count §7.3 fine-tunes a
transferred policy with, as in ``full``); 100 evaluation targets of at most 400 steps (the
medium runs' own evaluation protocol, so iteration 0's "in simulation" number is the run's
evaluation protocol on the same targets). Nothing is scaled down against ``full``: at these
sizes the whole procedure is cheap next to training, so the medium profile can afford the
thesis's own sizes; it pins the evaluation so it does not depend on the run's config.

Measured (one iteration, M = 1, on a copy of the medium ``exp2/env1-exp-map/seed0``, 2 cores
shared with the running medium campaign, i.e. 3 busy processes on 2 cores): direct transfer
(100 targets × 2 simulators) 3.9 s; collecting 2000 transitions with the simulator probe 1.5 s;
fitting d, 150 epochs on 1505 + 495 transitions, 8.5 s; fine-tuning 300 episodes in the
corrected simulator (RBPF running for the map term) plus the evaluation 97.8 s (150 episodes:
55 s). One iteration ≈ 108 s; the whole call 111.7 s.

Sizing: the fit grows with D (2000, 4000, 6000 transitions: ≈ 8.5, 17, 25 s), the rest stays,
so a seed ≈ 4 + 3 × 100 + 50 ≈ 355 s ≈ 6 min; 5 seeds on 2 workers are 3 rounds ≈ 18 min, and
at twice that (a busier machine, longer fine-tuning episodes of a weaker policy) ≈ 36 min, within
the 1 h budget of the medium campaign's 12 h.
"""

#: ``full``: the thesis's sizes. ``medium``: the medium campaign's (:data:`MEDIUM_SIZING`).
#: ``quick``: every size cut so the whole procedure runs in well under a minute on a laptop
#: (tests, notebooks). ``tiny``: seconds, for the sweep's tests. The logic is the same in all.
PROFILES = {
    "full": Sim2RealConfig(),
    "medium": Sim2RealConfig(transitions=2000, val_fraction=0.25, hidden=(300, 300, 300), epochs=150,
                             finetune_episodes=300, eval_targets=100, eval_max_steps=400),
    "quick": Sim2RealConfig(transitions=500, epochs=40, finetune_episodes=4, eval_targets=5),
    "tiny": Sim2RealConfig(transitions=40, epochs=3, batch_size=16, hidden=(16, 16, 16), finetune_episodes=2,
                           eval_targets=2, eval_max_steps=30),
}
