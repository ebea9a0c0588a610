"""Issue 21, class H (the rest): a closed standard input (``<&-``) or output (``>&-``) is no internal error.

With standard output closed every command stops at once with one error line
on stderr and exit 1 (its results would be lost), writing nothing. Standard
input is read only when asked for (``-``): closed, it changes nothing for the
other commands, and ``--data -`` gives one line naming ``<stdin>``. One case
of each runs in a shell that closes the stream, as a user's would; the others
call ``main`` as Python starts it then (``sys.stdout`` or ``sys.stdin`` None).
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import mdhcal
from mdhcal.cli import main

# The package under test, whatever folder the command runs in.
CLOSED = "standard output is closed; mdhcal prints its results there (redirect it to a file or /dev/null)"
ENV = {**os.environ, "PYTHONPATH": str(Path(mdhcal.__file__).resolve().parents[1])}


def shell(argv: tuple[object, ...], redirect: str, cwd: Path) -> subprocess.CompletedProcess:
    command = " ".join(shlex.quote(str(a)) for a in (sys.executable, "-m", "mdhcal", *argv))
    return subprocess.run(
        ["sh", "-c", f"{command} {redirect}"],
        capture_output=redirect != ">&-",
        cwd=cwd,
        env=ENV,
        timeout=300,
        text=True,
    )


def closed_stdout(argv: tuple[object, ...], cwd: Path) -> tuple[int, str]:
    """Run with stdout closed, stderr captured through a file (capture would open stdout again)."""
    err = cwd / "stderr.txt"
    command = " ".join(shlex.quote(str(a)) for a in (sys.executable, "-m", "mdhcal", *argv))
    done = subprocess.run(["sh", "-c", f"{command} >&- 2>{shlex.quote(str(err))}"], cwd=cwd, env=ENV, timeout=300)
    return done.returncode, err.read_text(encoding="utf-8")


def in_process(monkeypatch: pytest.MonkeyPatch, capsys, stream: str, *argv: object) -> tuple[int, str]:
    """main(argv) as Python starts it with a closed stream (``sys.stdout`` or ``sys.stdin`` None); (code, stderr)."""
    capsys.readouterr()
    with monkeypatch.context() as patch:
        patch.setattr(sys, stream, None)
        code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


def test_a_closed_stdout_is_one_error_line_and_exit_1(tmp_path: Path) -> None:
    code, err = closed_stdout(("simulate", "--poses", 3, "-o", "-"), tmp_path)
    assert code == 1, err
    assert err == "mdhcal: error: " + CLOSED + "\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stderr.txt"]


@pytest.mark.parametrize(
    "argv",
    [
        ("--version",),
        ("simulate", "--poses", 3, "-o", "-"),
        ("simulate", "--poses", 3, "-o", "out.csv"),
        ("validate", "--calibration", "CAL", "--data", "DATA", "--json"),
        ("view", "--html", "scene.html"),
    ],
)
def test_every_command_refuses_a_closed_stdout_before_its_work(
    argv, calibrated: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)
    names = {"CAL": calibrated / "calibration.yaml", "DATA": data}
    code, err = in_process(monkeypatch, capsys, "stdout", *(names.get(str(a), a) for a in argv))
    assert (code, err) == (1, "mdhcal: error: " + CLOSED + "\n")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_a_closed_stdin_changes_nothing_for_commands_that_do_not_read_it(
    calibrated: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    calibration = calibrated / "calibration.yaml"
    for argv in [
        ("simulate", "--poses", 3, "-o", tmp_path / "sim.csv", "-q"),
        ("identify", "--data", data, "--out", tmp_path / "cal", "--no-report", "-q"),
        ("validate", "--calibration", calibration, "--data", data),
        ("compensate", "--calibration", calibration, "--targets", data, "-o", tmp_path / "commands.csv"),
    ]:
        code, err = in_process(monkeypatch, capsys, "stdin", *argv)
        assert code == 0, (argv, err)
    assert (tmp_path / "cal" / "calibration.yaml").is_file() and (tmp_path / "commands.csv").is_file()


def test_data_from_a_closed_stdin_is_one_error_line(calibrated: Path, tmp_path: Path) -> None:
    done = shell(("validate", "--calibration", calibrated / "calibration.yaml", "--data", "-"), "<&-", tmp_path)
    assert done.returncode == 1
    assert done.stderr.strip() == "mdhcal: error: <stdin>: standard input is closed; give the file, or pipe the data in"
