import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(tmp_path_factory):
    """Tests compile into their own cache unless RIDSIM_CACHE is set (CI starts cold anyway)."""
    if "RIDSIM_CACHE" not in os.environ:
        os.environ["RIDSIM_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
