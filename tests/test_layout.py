"""The package layout is its data flow: every import points to an earlier stage, and no two modules import each other.

The imports are read from the source with :mod:`ast` (``tests/source_tree.py``:
top-level and function-level ones alike), so a lazy import cannot hide a
backward arrow. Library errors name no CLI flag, and unit factors come from
mdhcal.units. The boundaries between stages (cli/ on top, private modules,
curated exports, Pinocchio) are in ``test_layout_boundaries.py``, the tests'
own layout in ``test_layout_tests.py``.
"""

from __future__ import annotations

import ast
import itertools
import math
import re
from pathlib import Path

import pytest

from .source_tree import PACKAGE, internal_imports, module_name, parsed, stage_key

# The stages in data-flow order; a module may import from its own stage and the ones before it.
STAGES = (
    (
        "_version",
        "_lazy",
        "_blas",
        "_threads",
        "exceptions",
        "units",
        "_arrays",
        "_text",
        "_yaml",
        "_runs",
        "_file_kinds",
        "_fs",
        "_set_manifest",
        "_swap_checks",
        "_atomic",
        "_output_file",
    ),
    ("model", "resources"),
    ("measurements",),
    ("identification",),
    ("calibration",),
    ("analysis",),
    ("simulation",),
    ("report",),
    ("workflow",),
    ("cli", "__main__"),
)
RANK = {name: rank for rank, names in enumerate(STAGES) for name in names}


def stage_of(dotted: str) -> int | None:
    """The stage rank of an mdhcal module; None for the package itself (its ``__init__`` re-exports)."""
    parts = dotted.split(".")
    return None if len(parts) == 1 else RANK[parts[1]]


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_module_belongs_to_a_stage() -> None:
    names = {module_name(p).split(".")[1] for p in MODULES if module_name(p) != "mdhcal"}
    assert names <= set(RANK), f"modules outside the stage list: {sorted(names - set(RANK))}"


@pytest.mark.parametrize("path", [p for p in MODULES if module_name(p) != "mdhcal"], ids=module_name)
def test_imports_point_to_earlier_stages(path: Path) -> None:
    here = stage_of(module_name(path))
    backward = sorted(
        target
        for target in internal_imports(path)
        if stage_of(target) is None or stage_of(target) > here  # the top-level package counts as the last stage
    )
    assert not backward, f"{module_name(path)} (stage {here}) imports later stages: {backward}"


def test_no_two_modules_import_each_other() -> None:
    graph = {module_name(p): internal_imports(p) for p in MODULES}
    mutual = [(a, b) for a, b in itertools.combinations(sorted(graph), 2) if b in graph[a] and a in graph[b]]
    # A package's __init__ re-exporting its own module, which imports a sibling through the
    # package, is the one legitimate pair; anything else is a cycle.
    mutual = [(a, b) for a, b in mutual if not (b.startswith(a + ".") or a.startswith(b + "."))]
    assert not mutual, f"modules that import each other: {mutual}"


def test_no_import_cycles() -> None:
    names = _names()
    graph = {module_name(p): {t for t in internal_imports(p) if t in names} for p in MODULES}
    # packages import their own modules; a module importing its own package is allowed as long as
    # that package's __init__ does not import it back (checked by the mutual-import test)
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if nxt.startswith(node + ".") or node.startswith(nxt + "."):
                continue  # package <-> own submodule
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)


def _names() -> set[str]:
    return {module_name(p) for p in MODULES}


def test_package_init_imports_in_stage_order_without_noqa() -> None:
    source = (PACKAGE / "__init__.py").read_text(encoding="utf-8")
    assert "noqa: E402" not in source
    ranks = [stage_of(t) for t in _ordered_imports(PACKAGE / "__init__.py")]
    assert ranks == sorted(ranks), f"__init__ imports stages out of order: {ranks}"


def _ordered_imports(path: Path) -> list[str]:
    tree = parsed(path)
    out = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            out.append(f"mdhcal.{node.module}")
    return out


def test_curated_public_names() -> None:
    import mdhcal

    assert 20 <= len(mdhcal.__all__) <= 45  # issue 19: the jobs (load_robot, calibrate, validate, ...) join
    missing = [name for name in mdhcal.__all__ if not hasattr(mdhcal, name)]
    assert not missing
    # no module shares its name with a function it exports (``import mdhcal.identify`` once gave a function)
    for path in MODULES:
        stem = path.stem
        tree = parsed(path)
        functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert stem not in functions, f"{module_name(path)} defines a function of its own name"


# --- error messages: only cli/ names flags and commands --------------------------------------------------------

_FLAG = re.compile(r"""["'][^"']*(?<![\w-])--[a-z][a-z-]+[^"']*["']""")
_COMMAND = re.compile(
    r"""["'][^"']*\bmdhcal (demo|simulate|identify|validate|update|compensate|sensitivity|plan-poses|view)\b"""
)
_SCOPES = (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef)


def _scope_nodes(scope: ast.AST) -> list[ast.AST]:
    """The nodes of a module or function, without those of the functions and classes inside it."""
    found, stack = [], list(ast.iter_child_nodes(scope))
    while stack:
        node = stack.pop()
        found.append(node)
        if not isinstance(node, (*_SCOPES, ast.ClassDef, ast.Lambda)):
            stack.extend(ast.iter_child_nodes(node))
    return found


def _values_by_name(nodes: list[ast.AST]) -> dict[str, list[ast.AST]]:
    """What each local name is given: assignments, ``+=``, walrus, and ``name.append(x)`` / ``name.extend(x)``."""
    values: dict[str, list[ast.AST]] = {}
    for node in nodes:
        if isinstance(node, ast.Assign):
            pairs = [(t, node.value) for t in node.targets]
        elif isinstance(node, (ast.AnnAssign, ast.AugAssign, ast.NamedExpr)) and node.value is not None:
            pairs = [(node.target, node.value)]
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in {"append", "extend", "insert"}
        ):
            pairs = [(node.func.value, arg) for arg in node.args]
        else:
            continue
        for target, value in pairs:
            for name in ast.walk(target):
                if isinstance(name, ast.Name):
                    values.setdefault(name.id, []).append(value)
    return values


_LINE_END = re.compile(r"(?<=\r\n)|(?<=\n)|(?<=\r)(?!\n)")  # where ast's lines end: \r\n, \n or \r (not \f)


def _segment(lines: list[str], node: ast.AST) -> str:
    """``ast.get_source_segment`` on the source split once (it splits the whole source at every call)."""
    first, last = node.lineno - 1, node.end_lineno - 1  # type: ignore[attr-defined]
    start, end = node.col_offset, node.end_col_offset  # type: ignore[attr-defined]  (UTF-8 byte offsets)
    if first == last:
        return lines[first].encode()[start:end].decode()
    return "".join(
        [lines[first].encode()[start:].decode(), *lines[first + 1 : last], lines[last].encode()[:end].decode()]
    )


def raised_texts(source: str, tree: ast.Module | None = None) -> list[tuple[int, str]]:
    """The source of every raised expression, with what its local names were given before.

    ``raise InputError(f"... --frame ...")`` and ``msg = f"... --frame ..."; raise InputError(msg)``
    read alike: the text of the ``raise`` line is followed by the values of the names it uses. ``tree``: the
    source's, when it is parsed already.
    """
    tree, lines = tree or ast.parse(source), _LINE_END.split(source)
    found = []
    for scope in (n for n in ast.walk(tree) if isinstance(n, _SCOPES)):
        nodes = _scope_nodes(scope)
        values = _values_by_name(nodes)
        for node in nodes:
            if isinstance(node, ast.Raise) and node.exc is not None:
                used = [v for n in ast.walk(node.exc) if isinstance(n, ast.Name) for v in values.get(n.id, [])]
                text = "\n".join(_segment(lines, part) for part in (node.exc, *used))
                found.append((node.lineno, text))
    return sorted(found)


def cli_words_in_errors(source: str, tree: ast.Module | None = None) -> list[int]:
    """The lines of the raises whose message names a CLI flag ('--frame') or command ('mdhcal identify')."""
    return [line for line, text in raised_texts(source, tree) if _FLAG.search(text) or _COMMAND.search(text)]


def test_library_errors_do_not_name_cli_flags_or_commands() -> None:
    """Only cli/ knows flags ('--frame') and commands ('mdhcal identify'); the library names data."""
    offenders = [
        f"{module_name(path)}:{line}"
        for path in MODULES
        if stage_key(module_name(path)) != "cli"
        for line in cli_words_in_errors(path.read_text(encoding="utf-8"), parsed(path))
    ]
    assert not offenders, f"library errors that name CLI flags or commands: {offenders}"


@pytest.mark.parametrize(
    "source",
    [
        "raise InputError('give --frame tracker')",
        "def f():\n    raise InputError(f'{path}: run mdhcal identify first')",
        "def f():\n    msg = f'{path}: give --frame'\n    raise InputError(msg)",
        "def f():\n    msg = 'bad'\n    msg += ' (use --force)'\n    raise InputError(msg)",
        "def f():\n    parts = []\n    parts.append('--select cv')\n    raise InputError('; '.join(parts))",
        "def f():\n    if (msg := 'see mdhcal validate'):\n        raise InputError(msg)",
    ],
)
def test_cli_words_check_flags(source: str) -> None:
    assert cli_words_in_errors(source), source


@pytest.mark.parametrize(
    "source",
    [
        "def f():\n    msg = f'{path}:{line}: field x_mm is not a number'\n    raise InputError(msg)",
        "def f():\n    msg = 'bad'\n    raise InputError(msg)\ndef g():\n    msg = '--frame'\n    print(msg)",
        "x = 2 - -1\nraise ValueError(f'{x}')",
    ],
)
def test_cli_words_check_passes(source: str) -> None:
    assert not cli_words_in_errors(source), source


# --- unit factors: mdhcal.units holds the only ones ----------------------------------------------------------------

_MM_FACTORS = (1e3, 1e-3)  # 1000.0 is 1e3
_DEG_FACTORS = (math.pi / 180.0, 180.0 / math.pi)  # a pasted 0.017453292519943295 or 57.29577951308232
_ANGLE_FUNCTIONS = {"radians", "degrees", "deg2rad", "rad2deg"}  # np.*, math.*, and the same names imported bare
_UNIT_NAMES = {"MM", "DEG", "MM_PER_M", "DEG_PER_RAD"}
# Names whose whole value is 1e3 or 1e-3 for a reason that is not mm <-> m.
NOT_UNITS = {
    "ILL_CONDITIONED",  # identification/result.py: a condition number
    "WEIGHT_TOLERANCE",  # identification/solvers.py: a change of robust weights
    "initial_damping",  # identification/solvers.py: the first Levenberg-Marquardt lambda
    "DEFAULT_EFFORT",  # model/mdh.py: 1000 N m (N)
    "_UNIT_COEFFICIENT_RTOL",  # identification/identifiability.py: how close to 1 a coefficient is written as 1
    "_ARD_TOLERANCE",  # calibration/update.py: relative change at which the ARD fixed point has settled
}
# Being edited in parallel; the lead removes the exemption after merging.
UNIT_EXEMPT: set[str] = set()


def unit_conversions(source: str) -> list[str]:
    """Every unit conversion in ``source`` that bypasses :mod:`mdhcal.units`, as ``"line: what"``.

    Numbers and names are read from the syntax tree, so comments and
    docstrings may say 1e-3 or np.radians. Flagged: a float 1e3 or 1e-3 anywhere
    (an int 1000 only as a factor) unless it is the whole value of a name in
    :data:`NOT_UNITS`; 180 times or over pi; a pasted pi/180 or 180/pi;
    calls of radians, degrees, deg2rad, rad2deg; a ``degrees=`` keyword;
    copies of the units' factors (``_MM = MM``, ``1.0 / MM``).
    """
    tree = ast.parse(source)
    allowed: set[int] = set()  # ids of constants that are the whole value of a NOT_UNITS name
    factors: set[int] = set()  # ids of constants that are an operand of * or /
    found: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = {t.id if isinstance(t, ast.Name) else getattr(t, "attr", None) for t in targets}
            if names <= NOT_UNITS and node.value is not None:
                allowed.add(id(node.value))
            if _is_unit_copy(node.value):
                found.append(f"{node.lineno}: a copy of a unit factor")
        elif isinstance(node, ast.arguments):
            positional = node.posonlyargs + node.args
            pairs = list(zip(positional[len(positional) - len(node.defaults) :], node.defaults))
            pairs += [(a, d) for a, d in zip(node.kwonlyargs, node.kw_defaults) if d is not None]
            allowed |= {id(d) for a, d in pairs if a.arg in NOT_UNITS}
        elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
            factors |= {id(side) for side in (node.left, node.right)}
            if any(_number(side) == 180 for side in (node.left, node.right)) and _mentions_pi(node):
                found.append(f"{node.lineno}: 180 and pi")
        elif isinstance(node, ast.AugAssign) and isinstance(node.op, (ast.Mult, ast.Div)):
            factors.add(id(node.value))
        elif isinstance(node, ast.Call):
            name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
            if name in _ANGLE_FUNCTIONS:
                found.append(f"{node.lineno}: {name}()")
            if any(k.arg == "degrees" for k in node.keywords):
                found.append(f"{node.lineno}: degrees= keyword")
    for node in ast.walk(tree):
        value = _number(node)
        if value is None or id(node) in allowed:
            continue
        if value in _DEG_FACTORS or (value in _MM_FACTORS and (isinstance(value, float) or id(node) in factors)):
            found.append(f"{node.lineno}: {value!r}")
    return sorted(set(found), key=lambda s: int(s.split(":")[0]))


def _number(node: ast.AST) -> float | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return node.value
    return None


def _mentions_pi(node: ast.AST) -> bool:
    return any(
        isinstance(n, ast.Attribute) and n.attr == "pi" or isinstance(n, ast.Name) and n.id == "pi"
        for n in ast.walk(node)
    )


def _is_unit_copy(value: ast.AST | None) -> bool:
    """``MM``, ``units.DEG`` or ``1.0 / MM`` as the whole value of an assignment."""

    def unit(n: ast.AST) -> bool:
        return isinstance(n, ast.Name) and n.id in _UNIT_NAMES or isinstance(n, ast.Attribute) and n.attr in _UNIT_NAMES

    if isinstance(value, ast.BinOp) and isinstance(value.op, ast.Div):
        return _number(value.left) == 1 and unit(value.right)
    return value is not None and unit(value)


_UNIT_CHECKED = [p for p in MODULES if module_name(p) not in {"mdhcal.units", *UNIT_EXEMPT}]


@pytest.mark.parametrize("path", _UNIT_CHECKED, ids=module_name)
def test_unit_factors_come_from_units(path: Path) -> None:
    """mm and deg are converted with mdhcal.units' factors only (MM, DEG, MM_PER_M, DEG_PER_RAD)."""
    found = unit_conversions(path.read_text(encoding="utf-8"))
    assert not found, f"{module_name(path)} converts units without mdhcal.units: {found}"


def test_unit_exemptions_name_existing_modules() -> None:
    assert UNIT_EXEMPT <= _names(), f"stale exemptions: {sorted(UNIT_EXEMPT - _names())}"


@pytest.mark.parametrize(
    "source",
    [
        "x = y * 1e3",
        "x = y / 1000.0",
        "x = 1000 * y",
        "x *= 1e-3",
        "x = f'{y * 1e3:.3f} mm'",
        "_TO_MM = 1e3",
        "mm, deg = 1e-3, 0.017453292519943295",
        "x = {'m': ('mm', 1e3)}",
        "f(y, 1e-3)",
        "x = np.pi / 180.0",
        "x = 180 / math.pi",
        "x = y * np.pi / 180",
        "x = 57.29577951308232 * y",
        "x = np.radians(y)",
        "x = np.rad2deg(y)",
        "x = math.degrees(y)",
        "x = radians(y)",
        "r = Rotation.from_euler('zx', y, degrees=True)",
        "_MM = MM",
        "_DEG = units.DEG",
        "MM_PER_M = 1.0 / MM",
        "def f(scale=1e-3): pass",
    ],
)
def test_unit_check_flags(source: str) -> None:
    assert unit_conversions(source), source


@pytest.mark.parametrize(
    "source",
    [
        '"""1e-3 m is 1 mm; np.radians would do."""',
        "x = y * MM  # not y * 1e-3",
        "x = y * MM_PER_M",
        "ILL_CONDITIONED = 1e3",
        "def solve(initial_damping: float = 1e-3): pass",
        "x = y < 1e-9",
        "node.set_property('renderOrder', 1000)",
        "x = np.linspace(0.0, 2.0 * np.pi, 13)",
        "x = q_max_deg * 180.0",
        "x = (MM, 'mm') if prismatic else (DEG, 'deg')",
    ],
)
def test_unit_check_passes(source: str) -> None:
    assert not unit_conversions(source), source


# --- the command line's size: a shell over the library (issue 19) -------------------------------------------------

CLI_TARGET_LINES = 2000  # issue 19: "cli/ is under 2,000 lines"
CLI_HELD_LINES = 2200  # where cli/ stands (2,274 lines at 0.6.0, 2,189 in 0.7.0): it may shrink, never grow past this


def cli_lines() -> int:
    """The lines of every .py file under src/mdhcal/cli/ (flags/ included)."""
    return sum(len(path.read_text(encoding="utf-8").splitlines()) for path in (PACKAGE / "cli").rglob("*.py"))


def test_cli_does_not_grow() -> None:
    lines = cli_lines()
    assert lines < CLI_HELD_LINES, f"src/mdhcal/cli/ has {lines} lines: move the work into the library"


@pytest.mark.xfail(
    strict=True, reason="issue 19's bar: cli/ is at about 2,200 lines; lower CLI_HELD_LINES as it shrinks"
)
def test_cli_is_under_2000_lines() -> None:
    lines = cli_lines()
    assert lines < CLI_TARGET_LINES, f"src/mdhcal/cli/ has {lines} lines, issue 19 asks for under {CLI_TARGET_LINES}"
