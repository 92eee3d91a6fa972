import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(tmp_path_factory):
    """Tests compile into their own cache unless RIDSIM_CACHE is set (CI starts cold anyway),
    one for the session's xdist workers together (the folder above each worker's own): a model
    that two workers need is compiled once, the second waiting on the build lock
    (core/compile.py) instead of compiling it again."""
    if "RIDSIM_CACHE" not in os.environ:
        root = tmp_path_factory.getbasetemp()
        if os.environ.get("PYTEST_XDIST_WORKER"):     # popen-gwN: the session's is above
            root = root.parent
        folder = root / "cache"
        folder.mkdir(exist_ok=True)
        os.environ["RIDSIM_CACHE"] = str(folder)
    yield
