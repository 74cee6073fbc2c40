import os

import pytest

os.environ.setdefault("SLAMNAV_PROFILE", "quick")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One intra-op torch thread in every test: reproducible bits, and no OpenMP
    oversubscription under pytest-xdist. torch is imported only if the test already did."""
    import sys
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
