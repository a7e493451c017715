"""Shared fixtures: the prototype configuration and short-run helpers; the tests' own terrain
cache (never the user's ``~/.cache/skidsteer-env``)."""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

from skidsteer_env.config import load_vehicle

_CACHE: list[str] = []


def pytest_configure(config):
    if "SKIDSTEER_CACHE_DIR" not in os.environ:
        _CACHE.append(tempfile.mkdtemp(prefix="skidsteer-test-cache-"))
        os.environ["SKIDSTEER_CACHE_DIR"] = _CACHE[0]


def pytest_unconfigure(config):
    for folder in _CACHE:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="session")
def prototype():
    return load_vehicle("prototype")


TIERS = ("slow", "train")


def pytest_collection_modifyitems(config, items):
    """A test in the slow tier says why it must be slow: ``@pytest.mark.slow("reason")``."""
    for item in items:
        for name in TIERS:
            mark = item.get_closest_marker(name)
            if mark is not None and not (mark.args and isinstance(mark.args[0], str)):
                raise pytest.UsageError(f"{item.nodeid}: @pytest.mark.{name} needs its reason")
