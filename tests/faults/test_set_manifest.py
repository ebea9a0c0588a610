"""Issue 21, class M (last item): a set's files edited by hand no longer pass as the set.

A hand-edited calibration.yaml whose corrected.urdf no longer matches it was
drawn by ``view`` as it was. Each set now holds ``manifest.yaml``, the SHA-256
of each of its files; every reader that uses the set's files together refuses
a file whose bytes changed, with one line naming it. The SHA-256 are computed
here with hashlib from the files' bytes.
"""

from __future__ import annotations

import hashlib
import re
import shutil
from pathlib import Path

import pytest

from ..helpers import one_error_line, run, snapshot


@pytest.fixture
def cal(calibrated: Path, tmp_path: Path) -> Path:
    out = tmp_path / "cal"
    shutil.copytree(calibrated, out)
    return out


def _edit(path: Path) -> None:
    """What a hand edit does: one value changed (dd2's), the rest as written."""
    text = path.read_text(encoding="utf-8")
    edited, n = re.subn(r"(dd2: \{value: )-?[0-9.e+-]+", r"\g<1>1.5", text, count=1)
    if n == 0:  # a URDF: a joint origin moved
        edited, n = re.subn(r'xyz="([-0-9.e]+) ', r'xyz="0.123 ', text, count=1)
    assert n == 1 and edited != text
    path.write_text(edited, encoding="utf-8")


def test_the_manifest_holds_the_sha256_of_each_file_of_the_set(cal: Path) -> None:
    text = (cal / "manifest.yaml").read_text(encoding="utf-8")
    listed = dict(re.findall(r"^  (\S+): ([0-9a-f]{64})$", text, re.M))
    files = sorted(p.name for p in cal.iterdir() if p.name != "manifest.yaml")
    assert sorted(listed) == files == ["calibration.yaml", "corrected.mdh.yaml", "corrected.urdf"]
    for name, sha in listed.items():
        assert hashlib.sha256((cal / name).read_bytes()).hexdigest() == sha, name
    run_ids = {
        re.search(r"mdhcal run: (\S+)", (cal / n).read_text(encoding="utf-8"))[1] for n in [*files, "manifest.yaml"]
    }
    assert len(run_ids) == 1  # the manifest is a file of the set's run
    calibration = (cal / "calibration.yaml").read_text(encoding="utf-8")
    assert not any(sha in calibration for sha in listed.values())  # the file's own text is as before (golden files)


@pytest.mark.parametrize("edited", ["calibration.yaml", "corrected.urdf"])
def test_view_refuses_a_set_edited_by_hand_and_names_the_file(edited: str, cal: Path, tmp_path: Path) -> None:
    _edit(cal / edited)
    before = snapshot(cal)
    scene = tmp_path / "scene.html"
    code, _, err = run("view", "--calibration", cal / "calibration.yaml", "--html", scene)
    assert code == 1
    one_error_line(err, str(cal / edited), "changed since mdhcal wrote the set", "manifest.yaml")
    assert not scene.exists() and snapshot(cal) == before


@pytest.mark.parametrize("command", ["validate", "compensate", "export-urdf", "update"])
def test_every_reader_of_the_set_refuses_an_edited_calibration(
    command: str, cal: Path, data: Path, tmp_path: Path
) -> None:
    _edit(cal / "calibration.yaml")
    calibration = cal / "calibration.yaml"
    argv = {
        "validate": ("validate", "--calibration", calibration, "--data", data),
        "compensate": ("compensate", "--calibration", calibration, "--targets", data, "-o", tmp_path / "c.csv"),
        "export-urdf": ("export-urdf", "--calibration", calibration, "-o", tmp_path / "r.urdf"),
        "update": ("update", "--calibration", calibration, "--data", data, "--out", tmp_path / "new", "-q"),
    }[command]
    code, _, err = run(*argv)
    assert code == 1
    one_error_line(err, str(calibration), "changed since mdhcal wrote the set")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal"]


def test_a_calibration_copied_out_of_its_set_reads_alone(cal: Path, data: Path, tmp_path: Path) -> None:
    """The way out the message gives: the edited file alone is no set, and is read as it is."""
    _edit(cal / "calibration.yaml")
    alone = tmp_path / "alone" / "calibration.yaml"
    alone.parent.mkdir()
    shutil.copy(cal / "calibration.yaml", alone)
    code, out, err = run("validate", "--calibration", alone, "--data", data)
    assert code == 0, err


def test_an_unchanged_set_and_a_set_without_manifest_read_as_before(cal: Path, data: Path) -> None:
    assert run("validate", "--calibration", cal / "calibration.yaml", "--data", data)[0] == 0
    (cal / "manifest.yaml").unlink()  # a set of mdhcal 0.4.0
    _edit(cal / "calibration.yaml")
    assert run("validate", "--calibration", cal / "calibration.yaml", "--data", data)[0] == 0
