"""RBPFOptions lives in a light module: the config loader reads it without the kernels."""

import subprocess
import sys

import pytest

from slamnav.slam import resampling
from slamnav.slam.options import RESAMPLER_NAMES, RBPFOptions
from slamnav.validation import ConfigError


def test_importing_the_options_loads_no_heavy_module():
    code = ("import sys, slamnav.slam.options; "
            "print(','.join(m for m in ('numba', 'torch', 'pymunk', 'cv2') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_every_old_import_path_gives_the_same_class():
    import slamnav.slam
    from slamnav.slam.rbpf import RBPFOptions as from_rbpf
    assert from_rbpf is RBPFOptions and slamnav.slam.RBPFOptions is RBPFOptions


def test_the_resampler_names_are_the_implemented_ones():
    assert tuple(resampling.RESAMPLERS) == RESAMPLER_NAMES


@pytest.mark.parametrize("field, value", [("l_max", 40.0), ("l_free", 0.1), ("resampler", "best"),
                                          ("proposal_points", 4), ("alphas", (0.1, -1.0, 0.0, 0.0))])
def test_a_bad_option_is_named(field, value):
    with pytest.raises(ConfigError, match=f"RBPFOptions field '{field}'"):
        RBPFOptions(**{field: value})


def test_the_grid_dependent_defaults_follow_the_field_factor():
    """match_sigma and proposal_draw default to None and are filled per grid: σ 3 cm and the
    proposal's mean on maps finer than the 5 cm likelihood field (it pools ≥ 2 × 2 cells),
    σ 5 cm and a draw on maps as coarse as the field; a value given explicitly is kept."""
    o = RBPFOptions()
    assert o.match_sigma is None and o.proposal_draw is None
    for res, sigma, draw in [(0.01, 0.03, False), (0.02, 0.03, False), (0.04, 0.05, True), (0.05, 0.05, True),
                             (0.1, 0.05, True)]:
        g = o.for_grid(res)
        assert (g.match_sigma, g.proposal_draw) == (sigma, draw), res
    mine = RBPFOptions(match_sigma=0.04, proposal_draw=True).for_grid(0.01)
    assert (mine.match_sigma, mine.proposal_draw) == (0.04, True)
    coarse_field = RBPFOptions(match_resolution=0.01).for_grid(0.01)      # field at the map's own cells
    assert (coarse_field.match_sigma, coarse_field.proposal_draw) == (0.05, True)
    with pytest.raises(ConfigError, match="RBPFOptions field 'match_sigma'"):
        RBPFOptions(match_sigma=-0.01)


def test_the_filter_runs_on_the_filled_options():
    from slamnav.slam import RBPF
    fine, coarse = RBPF((0, 0, 1, 1), 0.01, 2, 0), RBPF((0, 0, 1, 1), 0.05, 2, 0)
    assert (fine.options.match_sigma, fine.options.proposal_draw) == (0.03, False)
    assert (coarse.options.match_sigma, coarse.options.proposal_draw) == (0.05, True)
    assert fine.beam_model.sigma == 0.03
