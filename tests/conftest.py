import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RULES = ROOT / "rules"
GOLDEN = Path(__file__).resolve().parent / "golden"
UPDATE = bool(os.environ.get("FZC_UPDATE_GOLDEN"))


@pytest.fixture
def rules_dir():
    return RULES
