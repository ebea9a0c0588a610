"""Issue 21, class E: the set swap keeps the folder's mode, group and setgid, and is checked before the run starts.

A read-only ``--out`` folder ended with the new set in place, the old one left
in ``cal.tmp-ID`` and every later run failing; a group-private setgid folder
came back world-readable, without setgid.

Root passes every permission check, and these tests may run as root: the
permission cases then make the folder read-only with chmod and replace the
access check with what the mode bits give a user who is not root (the real
``os.access`` when the tests do not run as root).
"""

from __future__ import annotations

import grp
import os
import shutil
import stat
from pathlib import Path

import pytest

import mdhcal._swap_checks

from ..helpers import one_error_line, run, snapshot


@pytest.fixture
def cal(calibrated: Path, tmp_path: Path) -> Path:
    out = tmp_path / "parent" / "cal"
    out.parent.mkdir()
    shutil.copytree(calibrated, out)
    return out


def identify(data: Path, out: Path) -> tuple[int, str, str]:
    return run("identify", "--data", data, "--out", out, "--no-report", "-q")


def _as_a_user(monkeypatch: pytest.MonkeyPatch) -> None:
    """As root, the access check of a user who is not root: the owner's write and search bits."""
    if os.geteuid() != 0:
        return
    wx = stat.S_IWUSR | stat.S_IXUSR
    monkeypatch.setattr(mdhcal._swap_checks, "_writable", lambda p: os.stat(p).st_mode & wx == wx)


def _other_group() -> int:
    """A group this process is not primarily in (root may give a folder any group)."""
    own = os.getegid()
    for group in grp.getgrall():
        if group.gr_gid != own:
            return group.gr_gid
    pytest.skip("no second group on this system")


def test_a_group_private_setgid_folder_keeps_its_mode_and_group(cal: Path, data: Path) -> None:
    gid = _other_group() if os.geteuid() == 0 else os.getegid()
    os.chown(cal, -1, gid)
    os.chmod(cal, 0o2770)
    code, _, err = identify(data, cal)
    assert code == 0, err
    st = os.stat(cal)
    assert stat.S_IMODE(st.st_mode) == 0o2770, oct(st.st_mode)
    assert st.st_gid == gid
    assert {os.stat(p).st_gid for p in cal.iterdir()} == {gid}  # the files took the setgid folder's group


def test_a_plain_folder_keeps_its_mode(cal: Path, data: Path) -> None:
    os.chmod(cal, 0o700)
    assert identify(data, cal)[0] == 0
    assert stat.S_IMODE(os.stat(cal).st_mode) == 0o700


def test_a_read_only_set_folder_is_refused_before_the_run(
    cal: Path, data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _as_a_user(monkeypatch)
    before = snapshot(cal)
    os.chmod(cal, 0o555)
    try:
        code, _, err = identify(data, cal)
    finally:
        os.chmod(cal, 0o755)
    assert code == 1
    one_error_line(err, str(cal), "is read-only", "write the set elsewhere")
    assert snapshot(cal) == before
    assert sorted(p.name for p in cal.parent.iterdir()) == ["cal"]  # no cal.tmp-ID left


def test_a_read_only_parent_folder_is_refused_before_the_run(
    cal: Path, data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _as_a_user(monkeypatch)
    before = snapshot(cal)
    os.chmod(cal.parent, 0o555)
    try:
        code, _, err = identify(data, cal)
    finally:
        os.chmod(cal.parent, 0o755)
    assert code == 1
    line = one_error_line(err, str(cal), f"cannot write in {cal.parent}", "permission denied")
    assert ".tmp-" not in line  # the folder the user gave, not a hidden temporary one
    assert snapshot(cal) == before


def test_a_group_the_new_set_could_not_keep_is_refused(cal: Path, data: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mdhcal._swap_checks, "_in_group", lambda gid: False)
    before = snapshot(cal)
    code, _, err = identify(data, cal)
    assert code == 1
    one_error_line(err, str(cal), "belongs to group", "could not keep it")
    assert snapshot(cal) == before


def test_a_mount_point_is_refused(cal: Path, data: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The target on another device than its parent (as a mount point is): a rename cannot move a set there."""
    real_stat = os.stat

    class _Moved:
        def __init__(self, st: os.stat_result) -> None:
            self._st = st

        def __getattr__(self, name: str) -> object:
            return self._st.st_dev + 1 if name == "st_dev" else getattr(self._st, name)

    def fake_stat(path, *args, **kwargs):
        st = real_stat(path, *args, **kwargs)
        return _Moved(st) if Path(path) == cal else st

    monkeypatch.setattr(mdhcal._swap_checks.os, "stat", fake_stat)
    code, _, err = identify(data, cal)
    assert code == 1
    one_error_line(err, str(cal), "is a mount point", "cannot cross file systems")


def test_an_earlier_set_that_cannot_be_removed_is_kept_aside_and_the_next_run_works(
    cal: Path, data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Permissions changed during the run: the old set was left as cal.tmp-ID and every later run failed."""
    import mdhcal._atomic

    def refuse(path: Path) -> None:
        raise PermissionError(13, "Permission denied", str(path))

    earlier = (cal / "calibration.yaml").read_bytes()
    monkeypatch.setattr(mdhcal._atomic, "_remove_tree", refuse)
    code, _, err = identify(data, cal)
    assert code == 0, err
    (kept,) = [p for p in cal.parent.iterdir() if p.name != "cal"]
    assert kept.name.startswith("cal.kept-") and (kept / "calibration.yaml").read_bytes() == earlier
    assert f"could not remove the earlier set (Permission denied): kept as {kept.name}" in err
    assert (cal / "calibration.yaml").read_bytes() != earlier  # the new set is in place
    monkeypatch.undo()
    code, _, err = identify(data, cal)
    assert code == 0, err
