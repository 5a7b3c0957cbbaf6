import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI explores the same examples every run (a landing must not hang on a lucky
# draw); locally each run draws new ones and keeps failures in .hypothesis/.
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parent.parent
RULES = ROOT / "rules"
GOLDEN = Path(__file__).resolve().parent / "golden"
UPDATE = bool(os.environ.get("FZC_UPDATE_GOLDEN"))


@pytest.fixture
def rules_dir():
    return RULES


@pytest.fixture(scope="session", autouse=True)
def kernel_cache_dir(request, tmp_path_factory):
    """Compiled kernels go to a folder in pytest's cache (kept between runs, so a
    second run loads them instead of compiling), never into the user's home."""
    cache = getattr(request.config, "cache", None)
    try:
        folder = Path(cache.mkdir("fzc-kernels")) if cache is not None else None
    except Exception:
        folder = None
    if folder is None:
        folder = tmp_path_factory.mktemp("fzc-kernels")
    old = os.environ.get("FZC_CACHE_DIR")
    os.environ["FZC_CACHE_DIR"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("FZC_CACHE_DIR", None)
    else:
        os.environ["FZC_CACHE_DIR"] = old
