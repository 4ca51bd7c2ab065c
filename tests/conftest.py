"""Shared pytest setup: a headless plotting backend, a private mesh cache, and the Chromium
used by browser tests."""

import os
import shutil
import tempfile

import pytest

# Before any test imports matplotlib.pyplot: no display on CI.
os.environ.setdefault("MPLBACKEND", "Agg")

# Generated tissue meshes go to a folder of this session's (inherited by the sweep workers),
# never into the user's ~/.cache.
_MESH_CACHE = tempfile.mkdtemp(prefix="workbench-test-meshes-")
os.environ["WORKBENCH_CACHE"] = _MESH_CACHE


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_MESH_CACHE, ignore_errors=True)


@pytest.fixture(scope="session")
def chromium_path() -> str:
    """Path of a Chromium executable; skips the test when none is installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path is not None:
            return path
    pytest.skip("chromium is not installed (CI installs it); browser test skipped")
