"""Studies and reports beside the thesis's experiments, each a ``python -m`` command that writes
its table under ``results/``:

* :mod:`~slamnav.studies.diagnosis` — why the map-term and r_diff arms stand still: reward
  variants trained side by side, and the cheap checks that chose them;
* :mod:`~slamnav.studies.pose_error` — the SLAM pose error a trained SLAM-pose policy sees;
* :mod:`~slamnav.studies.sim2real_noise` — Algorithm 9 with the fine-tuning's exploration noise
  scaled, to see whether the noise makes its iterations drift.

They use the core (:mod:`slamnav.train`, :mod:`slamnav.experiments`, :mod:`slamnav.sim2real`);
the core never imports them.
"""
