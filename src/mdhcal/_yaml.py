"""YAML reading that remembers line numbers, for errors that point at a line.

libyaml (PyYAML's C parser) reads when PyYAML has it, several times faster
than the pure-Python parser, with the same data and lines; a syntax error is
worded by the pure-Python parser. Files are written by the pure-Python emitter.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from ._text import brief, read_text
from .exceptions import InputError, clipped


class LineDict(dict):
    """A dict from YAML that knows the 1-based line of each key.

    Attributes:
        lines: key -> line number; ``start_line`` is the mapping's own line.
    """

    lines: dict[str, int]
    start_line: int | None = None


_LIBYAML = getattr(yaml, "__with_libyaml__", False)


class _LineMappings:
    """Mappings as :class:`LineDict` (mixed into a SafeLoader)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> LineDict:
        lines: dict[str, int] = {}
        for key_node, _ in node.value:
            key = str(key_node.value)
            if key in lines:  # PyYAML would keep the last one in silence
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{clipped(key)}' (first on line {lines[key]})", key_node.start_mark
                )
            lines[key] = key_node.start_mark.line + 1
        mapping = LineDict(super().construct_mapping(node, deep=True))
        mapping.lines = lines
        mapping.start_line = node.start_mark.line + 1
        return mapping


class _PythonLineLoader(_LineMappings, yaml.SafeLoader):
    pass


class _LineLoader(_LineMappings, yaml.CSafeLoader if _LIBYAML else yaml.SafeLoader):
    pass


# YAML 1.1 (PyYAML) reads 1e-3 or 6.75e2 without a dot as a string; people
# write them, so they are floats here (as in YAML 1.2).
_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+][0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


def _configure(loader: type) -> None:
    """LineDict mappings and YAML 1.2 floats for ``loader``."""
    loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, loader.construct_mapping)
    loader.yaml_implicit_resolvers = {
        key: [(tag, regexp) for tag, regexp in value if tag != "tag:yaml.org,2002:float"]
        for key, value in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


_configure(_PythonLineLoader)
_configure(_LineLoader)


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file; syntax errors become :class:`InputError` with the line."""
    path = Path(path)
    return parse_yaml(read_text(path), path)


def parse_yaml(text: str, path: Path | None = None) -> Any:
    """Parse YAML text, remembering lines; errors name ``path`` and the line."""
    try:
        return yaml.load(text, Loader=_LineLoader)  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as fast_error:
        err = _python_error(text) or fast_error
        mark = getattr(err, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        raise InputError(f"invalid YAML: {getattr(err, 'problem', err)}", path=path, line=line) from err
    except RecursionError:
        raise InputError("invalid YAML: nested too deeply", path=path) from None


def _python_error(text: str) -> yaml.YAMLError | None:
    """The pure-Python parser's error on ``text`` (its wording, whichever parser failed first)."""
    try:
        yaml.load(text, Loader=_PythonLineLoader)  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as err:
        return err
    except RecursionError:  # nested too deeply for the pure-Python parser: keep libyaml's error
        return None
    return None


def line_of(mapping: Any, key: str | None = None) -> int | None:
    """Line of ``key`` in a mapping read by :func:`read_yaml`, if known."""
    if not isinstance(mapping, LineDict):
        return None
    if key is not None and key in mapping.lines:
        return mapping.lines[key]
    return mapping.start_line


def is_number(value: object) -> bool:
    """True for an int or float (not a bool), as YAML reads a number."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def is_finite_number(value: object) -> bool:
    """True for a number that is a finite double (a whole number of 400 digits is not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the doubles
        return False


def get_entry(
    mapping: dict, key: str, kind: str, check: Callable[[object], bool], where: str = "", *, path: Path | None = None
) -> object:
    """``mapping[key]`` when ``check`` accepts it, else an :class:`InputError` naming file, line and ``where + key``.

    The one shape of every typed getter here: "missing value" (at the mapping's line) when the key is absent,
    "expected <kind>, got <value>" (at the key's line) when ``check`` refuses the value. ``path`` None leaves
    the file to the caller (:func:`with_path`).
    """
    if key not in mapping:
        raise InputError("missing value", path=path, line=line_of(mapping), field=where + key)
    value = mapping[key]
    if not check(value):
        raise InputError(
            f"expected {kind}, got {brief(value)}", path=path, line=line_of(mapping, key), field=where + key
        )
    return value


def with_path(error: InputError, path: Path | None) -> InputError:
    """``error`` naming ``path`` when it names no file (a getter called without one)."""
    if error.path is not None or path is None:
        return error
    return InputError(error.reason, path=path, line=error.line, field=error.field)


def get_text(
    mapping: dict, key: str, where: str = "", *, path: Path | None = None, optional: bool = False
) -> str | None:
    """A string; with ``optional``, None when absent or null."""
    if optional and mapping.get(key) is None:
        return None
    return str(get_entry(mapping, key, "text", lambda v: isinstance(v, str), where, path=path))


def get_count(mapping: dict, key: str, where: str = "", *, path: Path | None = None) -> int:
    """A whole number >= 0 (not a bool)."""
    kind = "a whole number >= 0"
    return int(
        get_entry(
            mapping, key, kind, lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0, where, path=path
        )
    )


def get_flag(mapping: dict, key: str, where: str = "", *, path: Path | None = None) -> bool:
    """``true`` or ``false``."""
    return bool(get_entry(mapping, key, "true or false", lambda v: isinstance(v, bool), where, path=path))


def get_mapping(mapping: dict, key: str, where: str = "", *, path: Path | None = None) -> dict:
    """A mapping."""
    return get_entry(mapping, key, "a mapping", lambda v: isinstance(v, dict), where, path=path)  # type: ignore[return-value]


def get_number(
    mapping: dict,
    key: str,
    where: str = "",
    *,
    path: Path | None = None,
    default: float | None = None,
    required: bool = True,
    bounds: tuple[float, float] | None = None,
    finite: bool = True,
) -> float | None:
    """A number from ``mapping[key]`` (within ``bounds``, a physical range), or an error naming file, line and key.

    Args:
        mapping, key: Where the number is.
        where: Prefix of the key in errors (``identification.``).
        path: The file named in errors; None leaves it to the caller.
        default: Returned when the key is absent or null.
        required: False returns ``default`` (None) for an absent key instead of an error.
        bounds: (low, high) the value must lie in, in the key's unit.
        finite: False also takes ``.nan`` and ``.inf`` (a condition number may be infinite).
    """
    if key not in mapping or mapping[key] is None:
        if required and default is None:
            raise InputError("missing value", path=path, line=line_of(mapping), field=where + key)
        return default
    value = mapping[key]
    if not is_number(value):
        reason = f"expected a number, got {brief(value)}"
        raise InputError(reason, path=path, line=line_of(mapping, key), field=where + key)
    if finite and not is_finite_number(value):
        raise InputError("value is not finite", path=path, line=line_of(mapping, key), field=where + key)
    value = float(value)
    check_bounds([value], bounds, mapping, key, path)
    return value


def get_rows(
    mapping: dict,
    key: str,
    where: str = "",
    *,
    path: Path | None = None,
    default: list | None = None,
    size: int = 3,
    one: bool = False,
) -> npt.NDArray[np.float64]:
    """A list of rows of ``size`` finite numbers (or one row), as an array (N, size).

    With ``one``, exactly one flat row, returned with shape (size,). The error
    names the first bad entry (``... but matrix[3][4] is nan``), not the whole value.
    """
    value = mapping.get(key, default)
    problem = _rows_problem(value, size, one, key)
    if problem:
        raise InputError(problem, path=path, line=line_of(mapping, key), field=where + key)
    array = np.array(value, dtype=float)
    return array.reshape(size) if one else array.reshape(-1, size)


def _rows_problem(value: object, size: int, one: bool, name: str) -> str | None:
    """What is wrong with ``value`` as rows of ``size`` finite numbers, or None."""
    flat = isinstance(value, list) and not any(isinstance(row, list) for row in value)
    wanted = f"a list of {size} finite numbers" if one or flat else f"rows of {size} finite numbers"
    if not isinstance(value, list) or not value:
        return f"expected {wanted}, got {brief(value)}"
    if one and not flat:
        return f"expected one row of {size} finite numbers, got {len(value)} rows"
    rows = [value] if flat else value
    for i, row in enumerate(rows):
        at = name if flat else f"{name}[{i}]"
        if not isinstance(row, list):
            return f"expected {wanted}, but {at} is {brief(row)}"
        if len(row) != size:
            return f"expected {wanted}, but {at} has {len(row)}"
        for j, entry in enumerate(row):
            if not is_finite_number(entry):
                return f"expected {wanted}, but {at}[{j}] is {brief(entry)}"
    return None


def check_bounds(
    values: list[float], bounds: tuple[float, float] | None, mapping: dict, key: str, path: Path | None
) -> None:
    """Raise naming file, line and key when a value is outside ``bounds`` (low, high), in the key's unit."""
    if bounds is None:
        return
    for value in values:
        if not bounds[0] <= value <= bounds[1]:
            reason = f"{value:g} is outside the physical range {bounds[0]:g} to {bounds[1]:g}"
            raise InputError(reason, path=path, line=line_of(mapping, key), field=key)


def get_vector(
    mapping: dict,
    key: str,
    size: int,
    *,
    path: Path | None,
    default: list[float] | None = None,
    bounds: tuple[float, float] | None = None,
) -> list[float]:
    """A list of ``size`` finite numbers from ``mapping[key]``, each within ``bounds`` (a physical range)."""
    if key not in mapping or mapping[key] is None:
        if default is None:
            raise InputError("missing value", path=path, line=line_of(mapping), field=key)
        return list(default)
    value = mapping[key]
    if not (isinstance(value, list) and len(value) == size and all(is_finite_number(v) for v in value)):
        raise InputError(
            f"expected a list of {size} finite numbers, got {brief(value)}",
            path=path,
            line=line_of(mapping, key),
            field=key,
        )
    check_bounds([float(v) for v in value], bounds, mapping, key, path)
    return [float(v) for v in value]


class _Dumper(yaml.SafeDumper):
    """The pure-Python emitter: libyaml's writes some tagged scalars differently (``!!float 5e-05`` for
    ``!!float '5e-05'``), and the files must stay byte for byte what earlier versions wrote."""


def _float_representer(dumper: yaml.SafeDumper, value: float) -> yaml.ScalarNode:
    # 15 significant digits: unit conversions (deg <-> rad, mm <-> m) then
    # round-trip to the same text, so writing a file read back is a fixed point.
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        return dumper.represent_float(value)
    return dumper.represent_scalar("tag:yaml.org,2002:float", repr(float(f"{value:.15g}")))


_Dumper.add_representer(float, _float_representer)


def as_written(data: Any) -> Any:
    """``data`` as :func:`dump_yaml` then :func:`parse_yaml` give it back, in memory: floats to 15 digits.

    Mappings become plain dicts (no lines: an error in them names no file line), tuples lists.
    """
    if isinstance(data, dict):
        return {key: as_written(value) for key, value in data.items()}
    if isinstance(data, (list, tuple)):
        return [as_written(value) for value in data]
    if isinstance(data, float) and math.isfinite(data):
        return float(f"{float(data):.15g}")  # the text _float_representer writes, read back
    if isinstance(data, float):
        return float(data)
    return data


def dump_yaml(data: Any, header: str = "") -> str:
    """YAML text with full float precision, keys in insertion order."""
    body = yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100)
    return header + body


_Dumper.add_representer(LineDict, lambda dumper, value: dumper.represent_dict(dict(value)))
