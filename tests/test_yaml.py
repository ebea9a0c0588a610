"""YAML with line numbers: libyaml reads and writes what the pure-Python classes do."""

from __future__ import annotations

import pytest
import yaml

from mdhcal import _yaml
from mdhcal._yaml import LineDict, dump_yaml, line_of, parse_yaml
from mdhcal.exceptions import InputError
from mdhcal.resources import default_model_path

from .helpers import ROOT

DOCUMENT = """\
name: arm
links:
  - {theta: 0, d: 6.75e2, a: 1e-3, note: 'x: y'}
  - theta: -0.5
    nested:
      deep: [1, 2.5, .inf]
path: /tmp/données/été.csv
"""


def _same(one: object, two: object) -> None:
    """Equal data, and equal lines in every mapping."""
    assert one == two
    if isinstance(one, LineDict):
        assert (one.lines, one.start_line) == (two.lines, two.start_line)
        for key in one:
            _same(one[key], two[key])
    elif isinstance(one, list):
        for a, b in zip(one, two):
            _same(a, b)


def _python_parse(text: str) -> object:
    return yaml.load(text, Loader=_yaml._PythonLineLoader)  # noqa: S506 - SafeLoader subclass


@pytest.mark.parametrize("text", [DOCUMENT, default_model_path().read_text(encoding="utf-8")])
def test_libyaml_reads_the_data_and_lines_of_the_python_parser(text: str) -> None:
    data = parse_yaml(text)
    _same(data, _python_parse(text))
    assert isinstance(data, LineDict)


def test_lines_and_yaml_1_2_floats() -> None:
    data = parse_yaml(DOCUMENT)
    assert line_of(data, "path") == 7 and line_of(data["links"][1], "nested") == 5
    assert data["links"][0]["d"] == 675.0 and data["links"][0]["a"] == 0.001 and data["links"][1]["theta"] == -0.5


def test_libyaml_writes_the_text_of_the_python_emitter() -> None:
    data = parse_yaml((ROOT / "urdf" / "kr210_r2700.mdh.yaml").read_text(encoding="utf-8"))
    data["long"] = [k / 7 for k in range(60)]
    data["text"] = "données: x\nsecond line"
    python = yaml.dump(data, Dumper=_PythonDumper, sort_keys=False, default_flow_style=None, width=100)
    assert dump_yaml(data) == python
    _same(parse_yaml(python), parse_yaml(dump_yaml(data)))


def test_a_syntax_error_is_worded_by_the_python_parser() -> None:
    with pytest.raises(InputError, match="^invalid YAML: mapping values are not allowed here") as caught:
        parse_yaml("a: 1\nb: c: d\n")
    assert caught.value.line == 2  # kept for the caller that names the file; a line of no file is not printed


class _PythonDumper(yaml.SafeDumper):
    pass


_PythonDumper.add_representer(float, _yaml._float_representer)
_PythonDumper.add_representer(LineDict, lambda dumper, value: dumper.represent_dict(dict(value)))
