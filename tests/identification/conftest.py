"""Fixtures of the identification tests."""

from __future__ import annotations

import pytest

from ..helpers import table5_cell


@pytest.fixture(scope="session")
def cell():
    """The shipped arm, nominal and true (Table 5's errors): ``(table, nominal robot, true robot)``."""
    return table5_cell()
