"""Class M: values no arm can have are refused where they are read: a model file's mass of 1e30 kg or a negative
inertia (a NaN mass in a URDF: tests/faults/test_urdf_values.py)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mdhcal.exceptions import InputError
from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.resources import default_model_path


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = default_model_path().read_text(encoding="utf-8")
    assert old in text, old
    path = tmp_path / "model.mdh.yaml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def _line(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if fragment in line)


@pytest.mark.parametrize(
    ("old", "new", "field", "reason"),
    [
        ("mass_kg: 320.0", "mass_kg: 1.0e+30", "mass_kg", "at most 100000 kg"),
        ("mass_kg: 320.0", "mass_kg: -3", "mass_kg", "must be positive"),
        ("[20.3, 20.3, 14.4,", "[-20.3, 20.3, 14.4,", "inertia_kg_m2", "must not be negative"),
        ("[20.3, 20.3, 14.4,", "[1.0, 1.0, 14.4,", "inertia_kg_m2", "at most the sum of the other two"),
        ("[20.3, 20.3, 14.4,", "[.nan, 20.3, 14.4,", "inertia_kg_m2", "expected a list of 6 finite numbers"),
    ],
)
def test_an_impossible_mass_or_inertia_is_refused_with_its_line(tmp_path, old, new, field, reason) -> None:
    path = _edited(tmp_path, old, new)
    with pytest.raises(InputError, match=re.escape(reason)) as caught:
        load_mdh_yaml(path)
    assert (caught.value.field, caught.value.line) == (field, _line(path, new.split(":")[-1].strip()[:6]))


def test_the_shipped_model_passes() -> None:
    table = load_mdh_yaml(default_model_path())
    assert all(link.inertia is not None and 0 < link.inertia.mass < 1e3 for link in table.links)
