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
