"""Shared fixtures: the repository root and the validated configuration."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture()
def config() -> dict:
    """A fresh copy of config/config.yaml (tests may modify it)."""
    with open(ROOT / "config" / "config.yaml") as fh:
        return yaml.safe_load(fh)
