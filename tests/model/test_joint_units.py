"""The joint unit by joint type has one home (mdhcal.units.JOINT_UNITS): every reader, writer and printer follows it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import InputError, MdhTable
from mdhcal.calibration.status import joint_unit
from mdhcal.measurements import MeasurementSet, load_measurements
from mdhcal.measurements.targets import file_units, load_targets, targets_csv
from mdhcal.measurements.writer import measurements_csv
from mdhcal.units import JOINT_UNITS


def _slider(table: MdhTable) -> MdhTable:
    """The test arm with joint 3 prismatic, stroke +-0.5 m."""
    links = list(table.links)
    links[2] = replace(links[2], joint_type="prismatic", q_min=-0.5, q_max=0.5)
    return replace(table, links=tuple(links))


def _units_everywhere(table: MdhTable) -> dict[str, tuple[str, ...]]:
    """The unit of each joint as every user of the rule sees it."""
    q = np.zeros((1, table.n_joints))
    ms = MeasurementSet(q=q, points=np.ones((1, 1, 3)))
    written = measurements_csv(ms, table=table).splitlines()[0].split(",")
    planned = targets_csv(table, q, ["P1"]).splitlines()[0].split(",")
    return {
        "links": tuple(link.unit for link in table.links),
        "table": table.joint_units,
        "targets file_units": tuple(file_units(table)),
        "measurement writer": tuple(name.rsplit("_", 1)[1] for name in written if name.startswith("q")),
        "planned poses": tuple(name.rsplit("_", 1)[1] for name in planned if name.startswith("q")),
        "compensation status": tuple(joint_unit(t)[1] for t in table.joint_types),
    }


def test_revolute_joints_in_deg_prismatic_in_mm_for_every_user(table: MdhTable) -> None:
    slider = _slider(table)
    for where, units in _units_everywhere(slider).items():
        assert units == ("deg", "deg", "mm", "deg", "deg", "deg"), where
    np.testing.assert_array_equal(slider.display_factors, [180.0 / np.pi] * 2 + [1000.0] + [180.0 / np.pi] * 3)
    assert joint_unit("prismatic") == (1e-3, "mm") and joint_unit("revolute") == (np.pi / 180.0, "deg")


def test_every_user_follows_the_one_rule_when_it_changes(table: MdhTable, monkeypatch: pytest.MonkeyPatch) -> None:
    """A second, private rule anywhere would keep writing mm here."""
    monkeypatch.setitem(JOINT_UNITS, "prismatic", ("m", "mm"))
    slider = _slider(table)
    for where, units in _units_everywhere(slider).items():
        assert units == ("deg", "deg", "m", "deg", "deg", "deg"), where
    assert slider.display_factors[2] == 1.0 and joint_unit("prismatic") == (1.0, "m")


@pytest.mark.parametrize(
    ("columns", "wrong", "kind"),
    [
        (("q1_deg", "q2_deg", "q3_deg"), "q3_deg", r"joint 3 \(joint_3\) is prismatic \(use _mm or _m\)"),
        (("q1_mm", "q2_deg", "q3_mm"), "q1_mm", r"joint 1 \(joint_1\) is revolute \(use _deg or _rad\)"),
    ],
)
def test_a_column_in_the_other_types_unit_is_refused_in_every_csv(
    columns: tuple[str, ...], wrong: str, kind: str, table: MdhTable
) -> None:
    slider = _slider(table)
    header = ",".join((*columns, "q4_deg", "q5_deg", "q6_deg"))
    readers = {
        "measurements": lambda: load_measurements(
            "m.csv", slider, text=header + ",x_mm,y_mm,z_mm\n0,0,0,0,10,0,1,2,3\n"
        ),
        "targets": lambda: load_targets("t.csv", slider, text=header + "\n0,0,0,0,10,0\n"),
    }
    for where, read in readers.items():
        with pytest.raises(InputError, match=kind) as info:
            read()
        assert (info.value.line, info.value.field) == (1, wrong), where


def test_a_prismatic_joint_reads_mm_and_m_as_the_same_metres(table: MdhTable) -> None:
    slider = _slider(table)
    for unit, value in (("mm", "-300"), ("m", "-0.3")):
        text = f"q1_deg,q2_deg,q3_{unit},q4_deg,q5_deg,q6_deg\n0,0,{value},0,10,0\n"
        assert load_targets("t.csv", slider, text=text).q[0, 2] == -0.3
