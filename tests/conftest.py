"""Shared fixtures."""

from __future__ import annotations

import pytest

from ftplan.config import Settings, load_settings


@pytest.fixture(scope="session")
def settings() -> Settings:
    return load_settings()
