"""Session-wide: plans are cached in a temporary folder, never in the user's ~/.cache."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _plan_cache_in_a_temporary_folder(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HARNESS_PLAN_CACHE", str(tmp_path_factory.mktemp("plan-cache")))
        yield
