"""The thesis text, for tests that check data against it: shared/thesis/*.txt beside the repository or beside
one of its parents (CI has it at ../shared). Without it a test is skipped, except in CI, where it fails."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def thesis_text() -> str:
    for parent in REPO.parents:
        for path in sorted((parent / "shared" / "thesis").glob("*.txt")):
            text = path.read_text()
            if "Table A.1:" in text:
                return text
    if os.environ.get("CI"):
        pytest.fail("thesis text not found in ../shared/thesis (CI must provide it)")
    pytest.skip("thesis text not found in any parent's shared/thesis/")
