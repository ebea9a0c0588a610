"""Output integrity: one run writes one set, files carry their run, nothing foreign is replaced, no link is followed.

Every test reproduces one class of defect and asserts three things: the exit
code, the message (file, line or field), and the state of the output folder
(untouched, or a complete new set). The run ids are read here with a regular
expression of their own, not with mdhcal's reader.
"""

from __future__ import annotations

import csv
import hashlib
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import mdhcal
from mdhcal._yaml import read_yaml
from mdhcal.calibration.files import calibration_from_data, load_calibration

from ..helpers import one_error_line, run, snapshot

SET = ("calibration.yaml", "corrected.mdh.yaml", "corrected.urdf", "report.html")
DEMO_SET = (*SET, "data.csv", "scene.html", "true_errors.yaml")
_RUN = re.compile(r"^(?:# mdhcal run: (\S+)|<!-- mdhcal run: (\S+) -->)$", re.M)


def run_ids(folder: Path) -> dict[str, str | None]:
    """File name -> the run id in its first lines (None without one), for every file of ``folder``."""
    out = {}
    for path in sorted(folder.iterdir()):
        head = "\n".join(path.read_text(encoding="utf-8").splitlines()[:10])
        match = _RUN.search(head)
        out[path.name] = None if match is None else match.group(1) or match.group(2)
    return out


def assert_complete_set(folder: Path, names=SET[:3]) -> str:
    """``folder`` holds exactly ``names`` and the set's manifest, all of one run; that run's id."""
    ids = run_ids(folder)
    assert sorted(ids) == sorted((*names, "manifest.yaml")), sorted(ids)
    assert len(set(ids.values())) == 1 and None not in ids.values(), ids
    path = folder / "calibration.yaml"
    calibration_from_data(read_yaml(path), path)  # and it reads (load_calibration refuses an unfinished run's folder)
    return ids["calibration.yaml"]


def leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(out.name + "."))


def run_with_stdin(monkeypatch: pytest.MonkeyPatch, text: str, *argv: object) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode("utf-8")), encoding="utf-8"))
    return run(*argv)


@pytest.fixture(scope="module")
def other_data(tmp_path_factory) -> Path:
    """Other poses: what a run writes from them differs from the earlier set in every file."""
    path = tmp_path_factory.mktemp("sim") / "other.csv"
    code, _, err = run("simulate", "--poses", 12, "--split", "--seed", 4, "-o", path, "-q")
    assert code == 0, err
    return path


@pytest.fixture(scope="module")
def two_sets(data: Path, tmp_path_factory) -> tuple[Path, Path]:
    """Two complete sets of two runs (without reports: they take long to make)."""
    folders = []
    for name in ("a", "b"):
        out = tmp_path_factory.mktemp("sets") / name
        code, _, err = run("identify", "--data", data, "--out", out, "-q", "--no-report")
        assert code == 0, err
        folders.append(out)
    return folders[0], folders[1]


def fake_report(folder: Path, run_id: str) -> Path:
    """A report.html of run ``run_id``, as far as the marks go."""
    path = folder / "report.html"
    path.write_text(f"<!DOCTYPE html>\n<!-- mdhcal run: {run_id} -->\n<html><body>report</body></html>\n")
    return path


@pytest.fixture
def earlier(two_sets: tuple[Path, Path], tmp_path: Path) -> Path:
    """A copy of a complete set in this test's folder: the earlier result a run replaces."""
    out = tmp_path / "calib"
    shutil.copytree(two_sets[0], out)
    return out


# --- 1. one run writes one set --------------------------------------------------------------------------------


@pytest.mark.parametrize("writer", ["urdf", "report"])
def test_a_writer_that_fails_mid_set_leaves_the_earlier_set_byte_identical(
    writer: str, earlier: Path, other_data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mdhcal.report.html
    import mdhcal.workflow.run as identification

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device", "corrected.urdf" if writer == "urdf" else "report.html")

    if writer == "urdf":  # calibration.yaml and corrected.mdh.yaml are written by then
        monkeypatch.setattr(identification, "corrected_urdf_text", lambda model, calibration: full_disk)
    else:
        monkeypatch.setattr(mdhcal.report.html, "write_report", full_disk)
    before = snapshot(earlier)
    code, _, err = run("identify", "--data", other_data, "--out", earlier, "-q")
    assert code == 1
    one_error_line(err, "No space left on device")
    assert snapshot(earlier) == before
    assert leftovers(earlier) == []


def test_a_failed_demo_leaves_its_earlier_set_byte_identical(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import mdhcal.report.calibration_scene
    import mdhcal.report.scene

    out = tmp_path / "demo"
    monkeypatch.setattr(mdhcal.report.scene, "write_static_html", _fake_scene)  # meshcat takes seconds
    code, _, err = run("demo", "--out", out, "-q")
    assert code == 0, err
    run_id = assert_complete_set(out, DEMO_SET)
    # the set is one: calibration.yaml names the data file in place, with its hash
    record = load_calibration(out / "calibration.yaml").provenance.data
    assert record.file == str(out / "data.csv")
    assert record.sha256 == hashlib.sha256((out / "data.csv").read_bytes()).hexdigest()
    before = snapshot(out)

    def broken_scene(*args, **kwargs):
        raise OSError(5, "Input/output error", "scene.html")

    monkeypatch.setattr(mdhcal.report.calibration_scene, "write_scene_html", broken_scene)  # the set's last file
    code, _, err = run("demo", "--out", out, "-q")
    assert code == 1
    one_error_line(err, "scene.html", "Input/output error")
    assert snapshot(out) == before and assert_complete_set(out, DEMO_SET) == run_id
    assert leftovers(out) == []


# A run of the command line that stops (and says so on stderr) at one moment, to be killed there.
_PAUSING_RUN = r"""
import os, sys, time
stage, argv = sys.argv[1], sys.argv[2:]
import mdhcal.calibration.files as files
import mdhcal.workflow.calibrating as identification
import mdhcal.report.html as html
try:
    import mdhcal._atomic as atomic
except ImportError:  # a version that writes in place: the stages up to the report still pause
    import types
    atomic = types.SimpleNamespace(_exchange=None, _remove_tree=None)

def pause_at(name, real):
    def paused(*args, **kwargs):
        if name == stage:
            print("paused at " + name, file=sys.stderr, flush=True)
            time.sleep(300)
        return real(*args, **kwargs)
    return paused

identification._solve = pause_at("solve", identification._solve)
files.mdh_yaml_text = pause_at("mid-set", files.mdh_yaml_text)  # the table, after calibration.yaml
html.write_report = pause_at("report", html.write_report)
atomic._exchange = pause_at("swap", atomic._exchange)
atomic._remove_tree = pause_at("removal", atomic._remove_tree)
if stage == "between-renames":  # a system that cannot exchange two folders: two renames
    atomic._exchange = lambda a, b: False
    rename = os.rename
    def second_rename(src, dst):
        if ".tmp-" in os.fspath(src):
            print("paused at between-renames", file=sys.stderr, flush=True)
            time.sleep(300)
        return rename(src, dst)
    os.rename = second_rename
from mdhcal.cli import main
sys.exit(main(argv))
"""


def _start_paused(stage: str, argv: list[object], cwd: Path) -> subprocess.Popen:
    """The pausing run, once it has said that it is paused at ``stage``."""
    env = {**os.environ, "PYTHONPATH": str(Path(mdhcal.__file__).parents[1])}
    command = [sys.executable, "-c", _PAUSING_RUN, stage, *map(str, argv)]
    proc = subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    watchdog = threading.Timer(120, proc.kill)
    watchdog.start()
    try:
        seen = []
        while (line := proc.stderr.readline()) and line.strip() != f"paused at {stage}":
            seen.append(line)
        assert line, f"the run ended before {stage}: {''.join(seen)}"
    finally:
        watchdog.cancel()
    return proc


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
@pytest.mark.parametrize("stage", ["solve", "mid-set", "report", "swap", "removal", "between-renames"])
def test_a_run_killed_at_any_moment_leaves_the_earlier_or_the_new_set(
    stage: str, earlier: Path, other_data: Path, tmp_path: Path
) -> None:
    before, old_id = snapshot(earlier), assert_complete_set(earlier)
    argv = ["identify", "--data", other_data, "--out", earlier, "-q", *(["--no-report"] if stage != "report" else [])]
    proc = _start_paused(stage, argv, tmp_path)
    if stage == "mid-set":  # meanwhile a second run into the same folder is refused: the first holds its lock
        code, _, err = run(*argv)
        assert code == 1
        one_error_line(err, "another mdhcal run is writing", str(earlier))
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    proc.stderr.close()
    left = leftovers(earlier)
    if stage in ("solve", "mid-set", "report", "swap"):  # before the swap: the earlier set, as it was
        assert snapshot(earlier) == before
        assert len(left) == (stage != "solve") and all(".tmp-" in name for name in left)
    elif stage == "removal":  # after the swap: the new set; the earlier one beside it, whole
        assert assert_complete_set(earlier) != old_id
        assert len(left) == 1 and snapshot(earlier.parent / left[0]) == before
    else:  # between two renames: no folder, the earlier set and the new one beside it
        assert not earlier.exists()
        old = [name for name in left if ".old-" in name]
        new = [name for name in left if ".tmp-" in name]
        assert len(old) == len(new) == 1 and snapshot(earlier.parent / old[0]) == before
        assert assert_complete_set(earlier.parent / new[0]) != old_id
    # the next run deals with what the killed one left, says so, and writes a complete set
    code, _, err = run("identify", "--data", other_data, "--out", earlier, "-q", "--no-report")
    assert code == 0, err
    for name in left:
        verb = "restored" if ".old-" in name and stage == "between-renames" else "removed"
        assert re.search(rf"^mdhcal: note: {verb} .*{re.escape(name)}, left by an interrupted run$", err, re.M), err
    assert assert_complete_set(earlier) not in (old_id, None)
    assert leftovers(earlier) == []


def test_the_run_comment_of_html_and_xml_follows_the_declaration() -> None:
    """meshcat's page starts with a newline and indented <!DOCTYPE html>: the comment goes after it."""
    from mdhcal._runs import mark_markup, new_run_id, run_id_of_text

    run_id = new_run_id()
    for text in ("<!DOCTYPE html>\n<html>", "\n    <!DOCTYPE html>\n    <html>", "<?xml version='1.0'?><robot/>"):
        marked = mark_markup(text, run_id)
        assert marked.replace(f"<!-- mdhcal run: {run_id} -->\n", "").replace("?>\n<robot", "?><robot") == text
        assert marked.index("<!--") > marked.index("<!DOCTYPE" if "DOCTYPE" in text else "?>")
        assert run_id_of_text(marked) == run_id and _RUN.search(marked).group(2) == run_id


# --- 2. the files of a set carry one run id -------------------------------------------------------------------


def test_validate_compensate_and_update_refuse_files_of_two_runs(
    two_sets: tuple[Path, Path], data: Path, tmp_path: Path
) -> None:
    a, b = two_sets
    id_a, id_b = assert_complete_set(a), assert_complete_set(b)
    assert id_a != id_b
    mixed = tmp_path / "mixed"
    shutil.copytree(a, mixed)
    shutil.copy(b / "corrected.urdf", mixed / "corrected.urdf")  # a URDF of another run beside calibration.yaml
    calibration = mixed / "calibration.yaml"
    fragments = (str(calibration), str(mixed / "corrected.urdf"), id_a, id_b)
    code, out, err = run("validate", "--calibration", calibration, "--data", data)
    assert code == 1 and out == ""
    one_error_line(err, *fragments)
    code, _, err = run("compensate", "--calibration", calibration, "--targets", data, "-o", tmp_path / "c.csv")
    assert code == 1 and not (tmp_path / "c.csv").exists()
    one_error_line(err, *fragments)
    code, _, err = run("update", "--calibration", calibration, "--data", data, "--out", tmp_path / "u", "-q")
    assert code == 1 and not (tmp_path / "u").exists()
    one_error_line(err, *fragments)
    assert snapshot(mixed) == {**snapshot(a), "corrected.urdf": (b / "corrected.urdf").read_bytes()}
    # a report of another run is refused as well; a calibration file alone reads
    shutil.copy(a / "corrected.urdf", mixed / "corrected.urdf")
    fake_report(mixed, id_b)
    code, _, err = run("validate", "--calibration", calibration, "--data", data)
    assert code == 1
    one_error_line(err, str(mixed / "report.html"), id_b)
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(calibration, alone / "calibration.yaml")
    assert run("validate", "--calibration", alone / "calibration.yaml", "--data", data)[0] == 0


def test_files_without_a_run_id_still_read_and_do_not_mix_with_marked_ones(
    two_sets: tuple[Path, Path], data: Path, tmp_path: Path
) -> None:
    """A set of mdhcal 0.1.0 (no run ids) validates; its calibration file beside a marked URDF does not."""
    old = tmp_path / "old"
    old.mkdir()
    for name in SET[:3]:
        text = (two_sets[0] / name).read_text(encoding="utf-8")
        (old / name).write_text(re.sub(r"^.*mdhcal run: .*\n", "", text, count=1, flags=re.M), encoding="utf-8")
    assert set(run_ids(old).values()) == {None}
    code, _, err = run("validate", "--calibration", old / "calibration.yaml", "--data", data)
    assert code == 0, err
    shutil.copy(two_sets[1] / "corrected.mdh.yaml", old / "corrected.mdh.yaml")
    code, _, err = run("validate", "--calibration", old / "calibration.yaml", "--data", data)
    assert code == 1
    one_error_line(err, str(old / "calibration.yaml"), "corrected.mdh.yaml", "no run id")


# --- 3. files mdhcal did not write ----------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["identify", "update", "demo"])
def test_a_file_mdhcal_did_not_write_is_never_replaced(
    command: str, earlier: Path, two_sets: tuple[Path, Path], data: Path, tmp_path: Path
) -> None:
    mine = earlier / "report.html"
    mine.write_text("<html><body>my own notes</body></html>\n", encoding="utf-8")
    before = snapshot(earlier)
    argv = {
        "identify": ("identify", "--data", data, "--out", earlier),
        "update": ("update", "--calibration", two_sets[1] / "calibration.yaml", "--data", data, "--out", earlier),
        "demo": ("demo", "--out", earlier),
    }[command]
    code, out, err = run(*argv, "-q")
    assert code == 1 and out == ""
    one_error_line(err, str(mine), "was not written by mdhcal")
    assert snapshot(earlier) == before and leftovers(earlier) == []


@pytest.mark.parametrize("swap", ["exchange", "two renames"])
def test_an_earlier_result_is_replaced_as_a_whole_and_the_command_line_says_so(
    swap: str, earlier: Path, data: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mdhcal._atomic

    if swap == "two renames":  # a system without renameat2(RENAME_EXCHANGE)
        monkeypatch.setattr(mdhcal._atomic, "_exchange", lambda a, b: False)
    fake_report(earlier, assert_complete_set(earlier))
    old_id = assert_complete_set(earlier, SET)
    code, _, err = run("identify", "--data", data, "--out", earlier, "-q", "--no-report")
    assert code == 0, err
    notes = [line for line in err.splitlines() if "replaced the earlier mdhcal result" in line]
    assert len(notes) == 1 and str(earlier) in notes[0] and old_id in notes[0]
    assert assert_complete_set(earlier) != old_id  # the old report went with its set
    assert leftovers(earlier) == []


def test_an_input_inside_the_output_folder_is_refused(earlier: Path, tmp_path: Path) -> None:
    """The demo's data.csv carries a run id; identifying from it into its own folder would remove it."""
    demo_data = earlier / "data.csv"
    run_id = run_ids(earlier)["calibration.yaml"]
    code, _, err = run("simulate", "--poses", 12, "--split", "--seed", 3, "-o", tmp_path / "d.csv", "-q")
    assert code == 0, err
    text = (tmp_path / "d.csv").read_text(encoding="utf-8").splitlines()
    demo_data.write_text("\n".join([text[0], text[1], f"# mdhcal run: {run_id}", *text[2:]]) + "\n", encoding="utf-8")
    before = snapshot(earlier)
    code, _, err = run("identify", "--data", demo_data, "--out", earlier, "-q")
    assert code == 1
    one_error_line(err, str(demo_data), "is an input of this run")
    assert snapshot(earlier) == before


def _fake_scene(path, *args, **kwargs) -> Path:  # the rule is the subject here, not meshcat
    Path(path).write_text("<!DOCTYPE html>\n<html><body>scene</body></html>\n", encoding="utf-8")
    return Path(path)


@pytest.mark.parametrize("command", ["compensate", "view"])
def test_compensate_and_view_replace_only_what_mdhcal_wrote_or_with_force(
    command: str, earlier: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mdhcal.report.scene

    monkeypatch.setattr(mdhcal.report.scene, "write_static_html", _fake_scene)
    target = tmp_path / ("corrected.csv" if command == "compensate" else "scene.html")
    target.write_text("pose,q1_deg\nmine,1\n", encoding="utf-8")
    calibration = earlier / "calibration.yaml"
    argv = {
        "compensate": ("compensate", "--calibration", calibration, "--targets", data, "-o", target),
        "view": ("view", "--calibration", calibration, "--html", target),
    }[command]
    code, _, err = run(*argv)
    assert code == 1
    one_error_line(err, str(target), "refusing to overwrite", "--force")
    assert target.read_text(encoding="utf-8") == "pose,q1_deg\nmine,1\n"
    code, _, err = run(*argv, "--force")
    assert code == 0, err
    written = target.read_bytes()
    assert written != b"pose,q1_deg\nmine,1\n"
    if command == "compensate":
        assert next(csv.reader(io.StringIO(written.decode())))[-3:] == [
            "position_error_mm",
            "orientation_error_deg",
            "status",
        ]
    else:
        assert _RUN.search(written.decode()) is not None
    code, _, err = run(*argv)  # its own file: replaced without --force
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["calib", target.name])  # no temporary file left


# --- 4. never through a symbolic link -------------------------------------------------------------------------


@pytest.mark.parametrize("where", ["a file in the folder", "the folder itself"])
def test_a_set_is_never_written_through_a_symbolic_link(where: str, earlier: Path, data: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    precious = elsewhere / "calibration.yaml"
    precious.write_text("precious: true\n", encoding="utf-8")
    if where == "a file in the folder":
        (earlier / "calibration.yaml").unlink()
        (earlier / "calibration.yaml").symlink_to(precious)
        link, out = earlier / "calibration.yaml", earlier
    else:
        link = out = tmp_path / "linked"
        out.symlink_to(elsewhere, target_is_directory=True)
    before = snapshot(elsewhere)
    code, _, err = run("identify", "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, str(link), "symbolic link")
    assert snapshot(elsewhere) == before and link.is_symlink()
    assert leftovers(out) == []


@pytest.mark.parametrize("command", ["simulate", "plan-poses", "compensate", "view"])
def test_a_single_file_output_is_never_written_through_a_symbolic_link(
    command: str, earlier: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mdhcal.report.scene

    monkeypatch.setattr(mdhcal.report.scene, "write_static_html", _fake_scene)
    precious = tmp_path / "precious.csv"
    precious.write_text("# simulated by mdhcal: planned by mdhcal, but a link points here\n", encoding="utf-8")
    link = tmp_path / "out.csv"
    link.symlink_to(precious)
    argv = {
        "simulate": ("simulate", "--poses", 3, "-o", link),
        "plan-poses": ("plan-poses", "--n", 3, "--pool", 30, "-o", link, "-q"),
        "compensate": ("compensate", "--calibration", earlier / "calibration.yaml", "--targets", data, "-o", link),
        "view": ("view", "--calibration", earlier / "calibration.yaml", "--html", link),
    }[command]
    code, _, err = run(*argv, "--force")  # not even with --force
    assert code == 1
    one_error_line(err, str(link), "symbolic link")
    assert precious.read_text(encoding="utf-8").startswith("# simulated by mdhcal: planned by mdhcal, but")
    assert link.is_symlink() and link.resolve() == precious


def test_a_link_named_like_a_leftover_is_refused_and_not_followed(earlier: Path, data: Path, tmp_path: Path) -> None:
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "notes.txt").write_text("mine\n", encoding="utf-8")
    trap = earlier.parent / f"{earlier.name}.tmp-20250101T000000Z-abcdef"
    trap.symlink_to(precious, target_is_directory=True)
    before = snapshot(earlier)
    code, _, err = run("identify", "--data", data, "--out", earlier, "-q")
    assert code == 1
    one_error_line(err, str(trap), "not a folder mdhcal left")
    assert snapshot(precious) == {"notes.txt": b"mine\n"} and trap.is_symlink() and snapshot(earlier) == before


# --- 5. '-' is standard input and output ----------------------------------------------------------------------


def test_dash_is_standard_output_for_csv_outputs(
    earlier: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run("simulate", "--poses", 5, "--seed", 2, "-o", "-")
    assert code == 0, err
    assert run("simulate", "--poses", 5, "--seed", 2, "-o", tmp_path / "file.csv")[0] == 0
    assert out == (tmp_path / "file.csv").read_text(encoding="utf-8")  # the CSV and nothing else
    assert "wrote the CSV to standard output: 5 rows" in err
    code, planned, err = run("plan-poses", "--n", 8, "--pool", 60, "-o", "-", "-q")
    assert code == 0, err
    assert planned.startswith("# planned by mdhcal") and "D index" in err and "D index" not in planned
    code, corrected, err = run_with_stdin(
        monkeypatch, planned, "compensate", "--calibration", earlier / "calibration.yaml", "--targets", "-", "-o", "-"
    )
    assert code == 0, err
    rows = list(csv.DictReader(io.StringIO(corrected)))
    assert [r["pose"] for r in rows] == [f"M00{k}" for k in range(1, 9)] and all(r["status"] == "ok" for r in rows)
    assert "8 rows, 8 ok" in err
    assert not (tmp_path / "-").exists()


def test_dash_is_standard_input_for_data(earlier: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    text = data.read_text(encoding="utf-8")
    out = tmp_path / "from-stdin"
    code, stdout, err = run_with_stdin(monkeypatch, text, "identify", "--data", "-", "--out", out, "-q", "--no-report")
    assert code == 0, err
    assert stdout.startswith("data: <stdin>: 12 identification rows")
    assert_complete_set(out)
    calibration = load_calibration(out / "calibration.yaml")
    assert calibration.provenance.data.file == "<stdin>"
    assert calibration.provenance.data.sha256 == hashlib.sha256(data.read_bytes()).hexdigest()
    assert "'# target_offset_mm' comment of <stdin>" in calibration.provenance.target_offsets_source
    by_file = load_calibration(earlier / "calibration.yaml")
    assert calibration.values.tolist() == by_file.values.tolist()  # the same data, the same calibration
    code, stdout, err = run_with_stdin(
        monkeypatch, text, "validate", "--calibration", out / "calibration.yaml", "--data", "-", "--json"
    )
    assert code == 0, err
    assert '"data": "<stdin>"' in stdout


def test_bad_data_on_standard_input_names_stdin_and_the_line(
    earlier: Path, data: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lines = data.read_text(encoding="utf-8").splitlines()
    header = lines[2].split(",")
    row = lines[5].split(",")
    row[header.index("y_mm")] = "12.5.3"
    lines[5] = ",".join(row)
    out = tmp_path / "out"
    code, stdout, err = run_with_stdin(monkeypatch, "\n".join(lines) + "\n", "identify", "--data", "-", "--out", out)
    assert code == 1 and stdout == ""
    one_error_line(err, "<stdin>, line 6, field 'y_mm'", "not a number")
    assert snapshot(out) == {}
    code, _, err = run_with_stdin(
        monkeypatch,
        "pose,q1_deg\n",
        "compensate",
        "--calibration",
        earlier / "calibration.yaml",
        "--targets",
        "-",
        "-o",
        "-",
    )
    assert code == 1
    one_error_line(err, "<stdin>", "line 1", "q2_deg")


def test_dash_is_standard_input_for_the_pose_files_of_sensitivity_and_plan_poses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`sensitivity --data -` and `plan-poses --working -` read standard input (they looked for a file named '-')."""
    monkeypatch.chdir(tmp_path)
    assert (
        run("simulate", "--poses", 12, "--seed", 3, "--target-offset-mm", "10,20,300", "-o", "poses.csv", "-q")[0] == 0
    )
    text = (tmp_path / "poses.csv").read_text(encoding="utf-8")
    code, by_stdin, err = run_with_stdin(monkeypatch, text, "sensitivity", "--data", "-", "--json")
    assert code == 0, err
    code, given, err = run("sensitivity", "--data", "poses.csv", "--target-offset-mm", "10,20,300", "--json")
    assert code == 0, err
    assert by_stdin == given  # the poses and the sphere of the '# target_offset_mm' comment, read from stdin
    code, by_default, _ = run("sensitivity", "--data", "poses.csv", "--target-offset-mm", "60,40,100", "--json")
    assert by_default != given  # the sphere matters: the comparison above can fail
    code, shown_text, err = run_with_stdin(monkeypatch, text, "sensitivity", "--data", "-")
    assert code == 0, err
    assert "the 12 poses of <stdin>" in shown_text and "comment of <stdin>" in shown_text
    plan = ("plan-poses", "--n", 8, "--pool", 60, "-q")
    code, _, err = run_with_stdin(monkeypatch, text, *plan, "--working", "-", "-o", "from_stdin.csv")
    assert code == 0, err
    assert run(*plan, "--working", "poses.csv", "-o", "from_file.csv")[0] == 0

    def rows(name: str) -> list[str]:
        return [x for x in (tmp_path / name).read_text(encoding="utf-8").splitlines() if not x.startswith("#")]

    assert rows("from_stdin.csv") == rows("from_file.csv") and len(rows("from_file.csv")) == 9
    assert not (tmp_path / "-").exists()


# --- '-' for the single-file outputs that were left out: import-tracker -o -, example -, plan-poses' progress -----

LEICA = "Point ID;X  [mm];Y  [mm];Z  [mm]\nP1;1234,5;-20,25;1500,0\nP2;1300;10;1400\n"
JOINTS = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nP2,1,2,3,4,5,6\nP1,0,0,0,0,30,0\n"


def test_import_tracker_dash_is_standard_output(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`import-tracker -o -` wrote a file named '-'; now the CSV alone goes to standard output."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "leica.csv").write_text(LEICA, encoding="utf-8")
    (tmp_path / "joints.csv").write_text(JOINTS, encoding="utf-8")
    code, out, err = run("import-tracker", "leica.csv", "--joints", "joints.csv", "-o", "-")
    assert code == 0, err
    assert not (tmp_path / "-").exists()
    assert "wrote the CSV to standard output: 2 rows" in err and "--data - " in err
    rows = list(csv.DictReader(io.StringIO("".join(x for x in out.splitlines(True) if not x.startswith("#")))))
    got = [(r["pose"], float(r["x_mm"]), float(r["y_mm"]), float(r["q5_deg"])) for r in rows]
    assert got == [("P1", 1234.5, -20.25, 30.0), ("P2", 1300.0, 10.0, 5.0)]  # joined by pose id
    code, by_file, _ = run("import-tracker", "leica.csv", "--joints", "joints.csv", "-o", "joined.csv")
    assert code == 0 and (tmp_path / "joined.csv").read_text(encoding="utf-8") == out  # the same bytes


def test_import_tracker_names_the_force_flag(tmp_path: Path) -> None:
    """Its refusal said 'or force' (the library's keyword); the command line names '--force'."""
    (tmp_path / "leica.csv").write_text(LEICA, encoding="utf-8")
    (tmp_path / "joints.csv").write_text(JOINTS, encoding="utf-8")
    mine = tmp_path / "mine.csv"
    mine.write_text("my own notes\n", encoding="utf-8")
    code, _, err = run("import-tracker", tmp_path / "leica.csv", "--joints", tmp_path / "joints.csv", "-o", mine)
    assert code == 1
    one_error_line(err, str(mine), "not written by mdhcal import-tracker", "--force")
    assert mine.read_text(encoding="utf-8") == "my own notes\n"


def test_example_dash_is_refused_and_makes_no_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`mdhcal example -` made a folder named '-' (the rule of `--out -` for a set)."""
    monkeypatch.chdir(tmp_path)
    code, _, err = run("example", "-")
    assert code == 2, err
    assert err.startswith("mdhcal example: error: argument DIR: '-' stands for standard output")
    assert len(err.strip().splitlines()) == 1 and list(tmp_path.iterdir()) == []


def test_the_file_only_outputs_refuse_dash_as_a_usage_error(earlier: Path, tmp_path: Path, monkeypatch) -> None:
    """`view --html -` exited 1 ('this output cannot go ...') where `export-urdf -o -` exits 2: both are a flag's
    value that cannot be, one usage line naming the flag, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    calibration = earlier / "calibration.yaml"
    cases = (("view", "--html", "scene"), ("export-urdf", "-o", "URDF"))
    for command, flag, what in cases:
        code, out, err = run(command, "--calibration", calibration, flag, "-")
        assert (code, out) == (2, "")
        assert (
            err.strip()
            == f"mdhcal {command}: error: argument {flag}: give a file (the {what} cannot go to standard output)"
        )
    assert not (tmp_path / "-").exists()


def test_plan_poses_progress_names_standard_output(tmp_path: Path) -> None:
    """`plan-poses -o -` said 'writing <stdin>' for its output."""
    code, out, err = run("plan-poses", "--n", 8, "--pool", 60, "-o", "-")
    assert code == 0, err
    assert "[3/3] writing the CSV to standard output" in err and "<stdin>" not in err
    assert out.startswith("# planned by mdhcal")


def test_example_refuses_a_set_folder(earlier: Path, data: Path) -> None:
    """`mdhcal example calib` wrote 14 files beside a set, whose next run then refused to replace its folder."""
    before = snapshot(earlier)
    code, _, err = run("example", earlier, "-q")
    assert code == 1
    one_error_line(err, f"{earlier}: is the folder of the mdhcal set {earlier.name}/", "choose another folder")
    assert snapshot(earlier) == before
    code, _, err = run("identify", "--data", data, "--out", earlier, "--no-report", "-q")
    assert code == 0, err  # the set is still replaced as a whole
