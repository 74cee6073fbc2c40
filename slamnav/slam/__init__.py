"""Grid SLAM with a Rao-Blackwellized particle filter (thesis chapter 4, Appendix B).

Modules, one algorithm each:

* :mod:`~slamnav.slam.grid` — occupancy grids in log-odds, the inverse sensor model (eq. 4.10),
  world ↔ cell transforms, map certainty (eq. 5.11);
* :mod:`~slamnav.slam.motion` — the odometry motion model, sampled and linearised;
* :mod:`~slamnav.slam.scanmatch` — likelihood field, hill-climbing scan matcher, the Gaussian
  improved proposal (eq. B.3–B.5); :class:`ScanScorer` runs them compiled;
* :mod:`~slamnav.slam.reference` — every step of the filter in plain numpy/scipy, the code to
  read (``RBPF(..., engine="reference")`` runs on it);
* :mod:`~slamnav.slam.fast` — the numba kernels behind the matcher and the map update (the
  default engine), each tested against its reference function;
* :mod:`~slamnav.slam.resampling` — log-weights, n_eff (eq. 4.9), selective resampling;
* :mod:`~slamnav.slam.rbpf` — the filter (eq. 4.2, 4.7, B.6): :class:`RBPF`;
* :mod:`~slamnav.slam.options` — its settings, :class:`RBPFOptions` (standard library only:
  the config loader reads them without importing numba);
* :mod:`~slamnav.slam.mcl` — the plain particle filter of Algorithm 6, localising in a known map;
* :mod:`~slamnav.slam.metrics` — pose error and map quality against ground truth;
* :mod:`~slamnav.slam.engines` — the fast and the reference engine behind :class:`RBPF`.

The scripted lap that drives the simulator and runs the filter along it is
:func:`slamnav.demos.run_slam` (outside this package: ``slamnav.slam`` never imports
``slamnav.sim``).

The names below are imported on first use (a module ``__getattr__``), so that importing
:mod:`slamnav.slam.options` does not compile the kernels.
"""

import importlib

_HOME = {
    "slamnav.slam.grid": ("FREE", "OCCUPIED", "UNKNOWN", "GridGeometry", "OccupancyMaps", "SensorModel",
                          "log_map_posterior", "logit", "map_certainty", "prepare_scan", "sigmoid"),
    "slamnav.slam.mcl": ("MCL", "MCLOptions"),
    "slamnav.slam.metrics": ("MapQuality", "map_quality", "pose_errors"),
    "slamnav.slam.motion": ("sample_motion",),
    "slamnav.slam.options": ("RBPFOptions",),
    "slamnav.slam.rbpf": ("RBPF", "UpdateInfo"),
    "slamnav.slam.resampling": ("effective_sample_size", "selective_resample", "systematic_resample"),
    "slamnav.slam.scanmatch": ("ScanScorer", "gaussian_proposal", "hill_climb"),
}
_MODULE_OF = {name: module for module, names in _HOME.items() for name in names}

__all__ = [
    "RBPF", "RBPFOptions", "UpdateInfo", "MCL", "MCLOptions",
    "GridGeometry", "OccupancyMaps", "SensorModel", "prepare_scan", "logit", "sigmoid",
    "map_certainty", "log_map_posterior", "FREE", "OCCUPIED", "UNKNOWN",
    "sample_motion", "gaussian_proposal", "hill_climb", "ScanScorer",
    "effective_sample_size", "selective_resample", "systematic_resample",
    "MapQuality", "map_quality", "pose_errors",
]


def __getattr__(name):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
