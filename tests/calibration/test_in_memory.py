"""Calibration.from_result works in memory: the file's numbers without YAML text, and errors that name no file."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import InputError, MdhRobot, MdhTable
from mdhcal._yaml import as_written, dump_yaml, get_count, get_number, get_rows, get_text, parse_yaml
from mdhcal.calibration import files
from mdhcal.calibration.calibration import Calibration, field_values
from mdhcal.calibration.file_format import document, round_trip
from mdhcal.identification.result import identify
from mdhcal.identification.solvers import build_identification_problem
from mdhcal.simulation import simulate_experiment

from ..helpers import assert_same_to_the_bit

OFFSET = np.array([0.06, 0.04, 0.1])


@pytest.fixture(scope="module")
def result(table: MdhTable):
    experiment = simulate_experiment(table, target_offset=OFFSET, seed=5, n_identification=30, n_validation=5)
    nominal = MdhRobot.from_table(table).with_target_offset(OFFSET)
    return identify(build_identification_problem(nominal, experiment.identification))


def test_as_written_is_the_yaml_text_read_back(rng: np.random.Generator) -> None:
    """The in-memory rounding gives the numbers dump_yaml then parse_yaml give, for any double."""
    values = np.concatenate((rng.normal(size=200), rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, size=200)))
    data = {"a": [float(v) for v in values], "b": {"c": 1, "d": "text", "e": [[0.1, 1 / 3]], "f": True, "g": None}}
    assert as_written(data) == parse_yaml(dump_yaml(data))
    assert as_written({"x": 1 / 3})["x"] != 1 / 3  # 15 digits, not 17


def test_from_result_is_its_file_read_back_to_the_bit(result, tmp_path) -> None:
    calibration = Calibration.from_result(result)
    path = files.save_calibration(calibration, tmp_path / "calibration.yaml")
    assert_same_to_the_bit(files.load_calibration(path), calibration)


def test_from_result_makes_no_yaml_text(result, monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args, **kwargs):
        raise AssertionError("YAML text made or parsed in memory")

    monkeypatch.setattr("mdhcal._yaml.dump_yaml", refuse)
    monkeypatch.setattr("mdhcal._yaml.parse_yaml", refuse)
    for module in (document, files):
        for name in ("dump_yaml", "parse_yaml"):
            if hasattr(module, name):
                monkeypatch.setattr(module, name, refuse)
    assert Calibration.from_result(result).values.shape == result.values.shape


def test_an_error_in_memory_names_the_field_and_no_file_line(result) -> None:
    """A length error no arm holds (10 m): the in-memory check names dd2, with no file and no line."""
    values = np.array(result.values)
    values[result.parameters.index("dd2")] = 10.0
    calibration = Calibration.from_result(result)
    raw = replace(calibration, values=values)
    with pytest.raises(InputError, match="physical range") as info:
        round_trip(field_values(raw))
    assert (info.value.path, info.value.line, info.value.field) == (None, None, "dd2")
    assert "line" not in str(info.value)


def test_the_same_bad_entry_is_one_error_in_a_file_and_in_memory(tmp_path) -> None:
    """The typed getters are _yaml's: in a file they name file, line and key; in memory the key only."""
    text = "a: 1\nb:\n  count: -1\n  name: 7\n  rows: [[1, 2]]\n  x: many\n"
    in_file = parse_yaml(text, tmp_path / "f.yaml")["b"]
    in_memory = {"count": -1, "name": 7, "rows": [[1, 2]], "x": "many"}
    for get, key, message in (
        (get_count, "count", "expected a whole number >= 0, got -1"),
        (get_text, "name", "expected text, got 7"),
        (lambda m, k, w, path=None: get_rows(m, k, w, path=path), "rows", r"rows of 3 finite numbers, but rows\[0\]"),
        (get_number, "x", "expected a number, got 'many'"),
    ):
        with pytest.raises(InputError, match=message) as file_error:
            get(in_file, key, "b.", path=tmp_path / "f.yaml")
        with pytest.raises(InputError, match=message) as memory_error:
            get(in_memory, key, "b.")
        assert file_error.value.reason == memory_error.value.reason
        assert file_error.value.field == memory_error.value.field == f"b.{key}"
        assert file_error.value.line == 2 + list(in_memory).index(key) + 1 and memory_error.value.line is None
        assert file_error.value.path == tmp_path / "f.yaml" and memory_error.value.path is None
