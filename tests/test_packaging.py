"""pyproject.toml: one version, the license text, py.typed, runtime dependencies that runtime code uses."""

from __future__ import annotations

import re

import pytest

from mdhcal import __version__

from .helpers import ROOT

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

SRC = ROOT / "src" / "mdhcal"
# distribution -> the module the package imports
MODULES = {"pin": "pinocchio", "PyYAML": "yaml"}


@pytest.fixture(scope="module")
def pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_the_version_is_written_once(pyproject: dict) -> None:
    assert pyproject["project"]["dynamic"] == ["version"] and "version" not in pyproject["project"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "mdhcal._version.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", __version__)


def test_license_file_is_the_apache_2_text(pyproject: dict) -> None:
    assert pyproject["project"]["license"] == "Apache-2.0" and pyproject["project"]["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.split()[:4] == ["Apache", "License", "Version", "2.0,"]
    for heading in ("1. Definitions.", "4. Redistribution.", "9. Accepting Warranty or Additional Liability."):
        assert heading in text
    assert "END OF TERMS AND CONDITIONS" in text and len(text.splitlines()) == 202


def test_py_typed_ships_with_the_package(pyproject: dict) -> None:
    assert (SRC / "py.typed").is_file()
    assert "py.typed" in pyproject["tool"]["setuptools"]["package-data"]["mdhcal"]


def test_every_runtime_dependency_is_imported_by_the_package(pyproject: dict) -> None:
    source = "\n".join(path.read_text(encoding="utf-8") for path in SRC.rglob("*.py"))
    for requirement in pyproject["project"]["dependencies"]:
        name = re.match(r"[A-Za-z0-9_.-]+", requirement).group(0)
        module = MODULES.get(name, name.replace("-", "_"))
        assert re.search(rf"^\s*(import|from) {module}\b", source, re.M), f"{name}: no runtime code imports {module}"
    assert "example_robot_data" not in source  # test data only: the test extra
