"""Selecting parameters by names and groups (``kinematic,-dbeta2``)."""

from __future__ import annotations

import pytest

from mdhcal import load_default_table
from mdhcal.exceptions import OptionsError
from mdhcal.identification import ParameterSet, select_parameters


def test_select_parameters_groups_names_and_drops() -> None:
    table = load_default_table()
    kinematic = ParameterSet.kinematic(table)
    assert select_parameters("-link6", table, kinematic).names == [n for n in kinematic.names if not n.endswith("6")]
    assert len(select_parameters("kinematic,-dbeta2", table, kinematic)) == 24
    assert select_parameters("da2,dd3", table, kinematic).names == ["dd3", "da2"]  # Eq. (4) order
    assert select_parameters("alpha,target", table, kinematic).names[-3:] == ["target1_x", "target1_y", "target1_z"]
    assert "dbeta3" in select_parameters("kinematic,dbeta3", table, kinematic).names
    with pytest.raises(OptionsError, match="unknown parameter or group 'dx9'"):
        select_parameters("dd2,dx9", table, kinematic)
    with pytest.raises(OptionsError, match="dd7"):
        select_parameters("dd7", table, kinematic)
    with pytest.raises(OptionsError, match="selects no parameter"):
        select_parameters("dd2,-dd2", table, kinematic)
