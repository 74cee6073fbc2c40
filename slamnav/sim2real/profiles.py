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
    0 take the run's ``evaluation.targets``/``evaluation.max_steps``."""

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
    seed: int = 0

    def __post_init__(self):
        check(self, transitions=ge(8), val_fraction=between(0, 1, True, True), epochs=ge(1),
              batch_size=ge(1), lr=gt(0), hidden=all_of(size(lo=1), each(ge(1))), finetune_episodes=ge(1),
              eval_targets=ge(0), eval_max_steps=ge(0), collect_noise=ge(0), seed=ge(0))


#: ``full``: the thesis's sizes. ``quick``: every size cut so the whole procedure runs in well
#: under a minute on a laptop (tests, notebooks); the logic is the same.
PROFILES = {
    "full": Sim2RealConfig(),
    "quick": Sim2RealConfig(transitions=500, epochs=40, finetune_episodes=4, eval_targets=5),
}
