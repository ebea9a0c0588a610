"""Shared fixtures: a seeded generator, the nominal arm's table and robot (helpers: ``tests/helpers.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable, load_default_table


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def table() -> MdhTable:
    return load_default_table()


@pytest.fixture(scope="session")
def robot(table: MdhTable) -> MdhRobot:
    return MdhRobot.from_table(table)
