"""Hostile input past the data: the live viewer's exposure, URDFs that are not trees, XML that is not well-formed.

Each test reproduces one case and asserts the exit code, the message (file,
line, joint or link), and the state of the output folder (nothing written).
The viewer tests run ``mdhcal view`` in a subprocess and read its listening
sockets from /proc (Linux).
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import re
import selectors
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

import mdhcal
from mdhcal.exceptions import InputError, ModelError
from mdhcal.resources import DATA_DIR

from .. import tiago as tiago_data
from ..helpers import one_error_line, run, snapshot

SRC = Path(mdhcal.__file__).resolve().parents[1]
FRAMES = ("--base-frame", tiago_data.BASE_FRAME, "--tip-frame", tiago_data.TIP_FRAME)
linux_only = pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads sockets from /proc/net (Linux)")


# --- the live viewer ---------------------------------------------------------------------------------------------


def _address(local: str) -> tuple[str, int]:
    """``0100007F:1B58`` of /proc/net/tcp{,6} (32-bit words in host order) -> ('127.0.0.1', 7000)."""
    hex_ip, hex_port = local.split(":")
    raw = bytes.fromhex(hex_ip)
    if sys.byteorder == "little":
        raw = b"".join(raw[k : k + 4][::-1] for k in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw)), int(hex_port, 16)


def _listening(processes: list[tuple[int, str]]) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state that one of the (pid, start time) ``processes`` holds."""
    inodes = set()
    for pid in [process[0] for process in processes if _alive(process)]:
        with contextlib.suppress(OSError):  # the process is gone
            for fd in Path(f"/proc/{pid}/fd").iterdir():
                with contextlib.suppress(OSError):
                    target = os.readlink(fd)
                    if target.startswith("socket:["):
                        inodes.add(target[len("socket:[") : -1])
    found = set()
    for table in ("tcp", "tcp6"):
        path = Path("/proc/net") / table
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: TCP_LISTEN
                found.add(_address(fields[1]))
    return found


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state, ppid, ...), or None."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def _descendants(pid: int) -> list[tuple[int, str]]:
    """(pid, start time) of every process below ``pid``."""
    children: dict[str, list[int]] = {}
    for entry in Path("/proc").glob("[0-9]*"):
        if (fields := _stat(int(entry.name))) is not None:
            children.setdefault(fields[1], []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for child in children.get(str(todo.pop()), []):
            if (fields := _stat(child)) is not None:
                out.append((child, fields[19]))
                todo.append(child)
    return out


def _alive(process: tuple[int, str]) -> bool:
    """The process (pid, start time) still runs: not gone, not a zombie, not a new process with its pid."""
    fields = _stat(process[0])
    return fields is not None and fields[19] == process[1] and fields[0] != "Z"


@dataclass
class _Viewer:
    proc: subprocess.Popen
    url: str
    port: int
    processes: list[tuple[int, str]]  # (pid, start time) of mdhcal and the server it started


def _read_url(proc: subprocess.Popen, timeout: float) -> str:
    """The URL of the 'meshcat viewer: URL' line on the viewer's stdout."""
    deadline, buffer = time.monotonic() + timeout, b""
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while (found := re.search(rb"meshcat viewer: (\S+)\n", buffer)) is None:
            remaining = deadline - time.monotonic()
            assert remaining > 0 and selector.select(remaining), f"no viewer URL after {timeout} s: {buffer!r}"
            chunk = os.read(proc.stdout.fileno(), 4096)
            assert chunk, f"mdhcal view exited ({proc.wait()}): {buffer!r} {proc.stderr.read()!r}"
            buffer += chunk
    return found.group(1).decode()


@contextlib.contextmanager
def _viewer(cwd: Path, *options: str) -> Iterator[_Viewer]:
    """``mdhcal view`` running in a subprocess until its URL is printed; every process it started is killed after."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")])))
    command = [sys.executable, "-m", "mdhcal", "view", *options]
    proc = subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    processes = [(proc.pid, _stat(proc.pid)[19])]
    try:
        url = _read_url(proc, timeout=60.0)
        processes += _descendants(proc.pid)
        port = int(re.fullmatch(r"http://[^/]+:(\d+)/static/", url).group(1))
        yield _Viewer(proc, url, port, processes)
    finally:
        proc.kill()
        proc.wait(timeout=30)
        for process in processes[1:]:
            if _alive(process):  # only what this test started: a server left behind
                with contextlib.suppress(ProcessLookupError):
                    os.kill(process[0], signal.SIGKILL)
        proc.stdout.close()
        proc.stderr.close()


def _stop(viewer: _Viewer) -> tuple[int, str]:
    """SIGTERM to mdhcal: (its exit code, its stderr), once every process it started is gone."""
    viewer.proc.send_signal(signal.SIGTERM)
    code = viewer.proc.wait(timeout=30)
    deadline = time.monotonic() + 10.0
    while any(_alive(process) for process in viewer.processes) and time.monotonic() < deadline:
        time.sleep(0.05)
    return code, viewer.proc.stderr.read().decode()


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
@linux_only
def test_the_live_viewer_listens_on_127_0_0_1_only_and_sigterm_stops_its_server(tmp_path: Path) -> None:
    with _viewer(tmp_path) as viewer:
        assert viewer.url == f"http://127.0.0.1:{viewer.port}/static/"
        assert len(viewer.processes) >= 2, "no server process"
        addresses = _listening(viewer.processes)
        assert ("127.0.0.1", viewer.port) in addresses
        assert {ip for ip, _ in addresses} == {"127.0.0.1"}, addresses  # not 0.0.0.0 nor [::]; the command socket too
        code, err = _stop(viewer)
        assert code == 0, err
        assert err == "press Ctrl-C to stop the viewer\n"
        assert [process for process in viewer.processes if _alive(process)] == []  # the server did not outlive mdhcal
        assert _listening(viewer.processes) == set()
    assert snapshot(tmp_path) == {}


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
@linux_only
def test_host_widens_the_viewer_with_a_warning(tmp_path: Path) -> None:
    with _viewer(tmp_path, "--host", "0.0.0.0") as viewer:
        addresses = _listening(viewer.processes)
        assert {a for a in addresses if a[1] == viewer.port} == {("0.0.0.0", viewer.port)}, addresses
        assert {ip for ip, port in addresses if port != viewer.port} == {"127.0.0.1"}  # meshcat's command socket
        code, err = _stop(viewer)
        assert code == 0, err
        warning = err.splitlines()[0]
        assert warning.startswith("mdhcal: warning: the viewer listens on 0.0.0.0, not on this machine only"), err
        assert [process for process in viewer.processes if _alive(process)] == []
    assert snapshot(tmp_path) == {}


def test_view_html_builds_the_scene_offline(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import zmq

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("view --html started a process or opened a socket")

    monkeypatch.setattr(subprocess, "Popen", refuse)
    monkeypatch.setattr(zmq.Context, "socket", refuse)
    html = tmp_path / "scene.html"
    code, out, err = run("view", "--html", html)
    assert code == 0, err
    assert out == f"wrote {html}\n" and err == ""
    text = html.read_text(encoding="utf-8")
    assert "new MeshCat.Viewer" in text and text.count("data:application/octet-binary;base64,") > 20
    assert set(snapshot(tmp_path)) == {"scene.html"}

    code, _, err = run("view", "--html", tmp_path / "other.html", "--host", "0.0.0.0")
    assert code == 2
    assert "--host" in err and "--html starts no server" in err
    assert set(snapshot(tmp_path)) == {"scene.html"}


# --- URDFs that are not trees, not finite, not well-formed ---------------------------------------------------------


class _Hung(BaseException):
    """Raised by :func:`_deadline`; a BaseException, so the command line does not turn it into an exit code."""


@contextlib.contextmanager
def _deadline(seconds: float) -> Iterator[None]:
    """Fail instead of hanging (a loop in a URDF used to spin and grow memory without bound)."""

    def hung(signum: int, frame: object) -> None:
        raise _Hung(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _line_of(text: str, fragment: str | Callable[[str], int]) -> int:
    """1-based line where ``fragment`` first occurs in ``text`` (or where the function says)."""
    return fragment(text) if callable(fragment) else text[: text.index(fragment)].count("\n") + 1


def _end_of_joint(joint: str) -> Callable[[str], int]:
    """The line of the ``</joint>`` that closes ``joint``."""
    return lambda text: (
        _line_of(text[text.index(f'<joint name="{joint}" type=') :], "</joint>")
        + _line_of(text, f'<joint name="{joint}" type=')
        - 1
    )


def _at_end(xml: str) -> Callable[[str], str]:
    return lambda text: text.replace("</robot>", f"{xml}\n</robot>")


def _in_joint(joint: str, old: str, new: str) -> Callable[[str], str]:
    """Replace the first ``old`` after ``<joint name="joint" ...`` with ``new``."""

    def edit(text: str) -> str:
        at = text.index(old, text.index(f'<joint name="{joint}" type='))
        return text[:at] + new + text[at + len(old) :]

    return edit


SECRET = "SECRET-0123456789"

# case -> (edit of the TIAGo URDF text, the fragment whose line the message names, fragments of the message)
TIAGO_CASES = {
    "second parent (loop)": (
        _at_end('<joint name="loop_joint" type="fixed"><parent link="arm_3_link"/><child link="arm_2_link"/></joint>'),
        '<joint name="loop_joint"',
        ("joint 'loop_joint'", "link 'arm_2_link'", "'arm_2_joint'", "a URDF must be a tree"),
    ),
    "joint back to the base": (
        _at_end(
            '<joint name="back_joint" type="fixed"><parent link="arm_7_link"/><child link="base_footprint"/></joint>'
        ),
        '<joint name="back_joint"',
        ("joint 'back_joint'", "arm_7_link -> base_footprint", "closes a loop", "a URDF must be a tree"),
    ),
    "joint to itself": (
        _at_end('<joint name="self_joint" type="fixed"><parent link="arm_3_link"/><child link="arm_3_link"/></joint>'),
        '<joint name="self_joint"',
        ("joint 'self_joint'", "link 'arm_3_link' to itself"),
    ),
    "duplicated link": (
        _at_end('<link name="arm_4_link"/>'),
        '<link name="arm_4_link"/>',
        ("link 'arm_4_link' is defined twice", "first on line "),
    ),
    "duplicated joint": (
        _at_end(
            '<link name="extra_link"/><joint name="arm_4_joint" type="fixed"><parent link="arm_7_link"/>'
            '<child link="extra_link"/></joint>'
        ),
        '<link name="extra_link"/>',
        ("joint 'arm_4_joint' is defined twice", "first on line "),
    ),
    "unknown link": (
        _at_end('<joint name="lost_joint" type="fixed"><parent link="arm_7_link"/><child link="nowhere"/></joint>'),
        '<joint name="lost_joint"',
        ("joint 'lost_joint'", "child link 'nowhere' is not a link"),
    ),
    "two roots": (
        _at_end('<link name="floating_link"/>'),
        '<link name="floating_link"/>',
        ("'base_footprint' and 'floating_link' are both roots", "a URDF must be a tree"),
    ),
    "nan origin xyz": (
        _in_joint("arm_4_joint", 'xyz="-0.02 -0.027 -0.222"', 'xyz="nan 0 0"'),
        'xyz="nan 0 0"',
        ("joint 'arm_4_joint'", "field 'origin xyz'", 'xyz="nan 0 0"', "not three finite numbers"),
    ),
    "infinite origin rpy off the chain": (
        _in_joint("head_1_joint", '<origin rpy="0 0 0"', '<origin rpy="0 1e999 0"'),
        '<origin rpy="0 1e999 0"',
        ("joint 'head_1_joint'", "field 'origin rpy'", "not three finite numbers"),
    ),
    "nan axis": (
        _in_joint("arm_2_joint", '<axis xyz="0 0 1"/>', '<axis xyz="0 nan 1"/>'),
        '<axis xyz="0 nan 1"/>',
        ("joint 'arm_2_joint'", "field 'axis xyz'", "not three finite numbers"),
    ),
    "two-number origin": (
        _in_joint("arm_4_joint", 'xyz="-0.02 -0.027 -0.222"', 'xyz="-0.02 -0.027"'),
        'xyz="-0.02 -0.027"',
        ("joint 'arm_4_joint'", "field 'origin xyz'", "not three finite numbers"),
    ),
    "duplicated attribute": (
        _in_joint("arm_4_joint", "<origin ", '<origin xyz="0.5 0 0" '),
        '<origin xyz="0.5 0 0" ',
        ("not well-formed XML", "Attribute xyz redefined"),
    ),
    "unclosed element": (
        _in_joint("arm_4_joint", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 1">'),
        _end_of_joint("arm_4_joint"),  # libxml2 names the line of the mismatched end tag
        ("not well-formed XML", "mismatch"),
    ),
    "external entity in an attribute": (
        lambda text: text.replace(
            '<robot name="tiago">', '<!DOCTYPE robot [<!ENTITY xxe SYSTEM "secret.txt">]>\n<robot name="tiago&xxe;">'
        ),
        '<robot name="tiago&xxe;">',
        ("not well-formed XML", "external entity 'xxe'"),
    ),
    "external entity in text": (
        lambda text: text.replace(
            '<robot name="tiago">', '<!DOCTYPE robot [<!ENTITY xxe SYSTEM "secret.txt">]>\n<robot name="tiago">&xxe;'
        ),
        "<!DOCTYPE",
        ("the DOCTYPE declares entity 'xxe'", "not read"),
    ),
    "external DTD": (
        lambda text: text.replace('<robot name="tiago">', '<!DOCTYPE robot SYSTEM "secret.txt">\n<robot name="tiago">'),
        "<!DOCTYPE",
        ("the DOCTYPE names an external DTD (secret.txt)", "not read"),
    ),
}


@pytest.fixture(scope="module")
def tiago(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, Path]:
    """(TIAGo URDF text, its identification data as a measurement CSV)."""
    from mdhcal.model.extract import extract_mdh

    work = tmp_path_factory.mktemp("tiago")
    names = extract_mdh(
        tiago_data.DATA / tiago_data.URDF, tiago_data.BASE_FRAME, tiago_data.TIP_FRAME
    ).table.joint_names
    data = tiago_data.convert(tiago_data.DATA / tiago_data.TRAIN, work / "tiago.csv", names)
    return (tiago_data.DATA / tiago_data.URDF).read_text(encoding="utf-8"), data


@pytest.mark.parametrize("case", sorted(TIAGO_CASES))
def test_identify_refuses_a_urdf_that_is_not_a_finite_well_formed_tree(
    case: str, tiago: tuple[str, Path], tmp_path: Path
) -> None:
    original, data = tiago
    edit, marker, fragments = TIAGO_CASES[case]
    text = edit(original)
    assert text != original and (callable(marker) or text.count(marker) == 1)
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(text, encoding="utf-8")
    (tmp_path / "secret.txt").write_text(SECRET, encoding="utf-8")
    out = tmp_path / "out"
    with _deadline(5.0):
        code, stdout, err = run("identify", "--urdf", urdf, *FRAMES, "--data", data, "--out", out, "-q")
    assert code == 1
    one_error_line(err, f"{urdf}, line {_line_of(text, marker)}", *fragments)
    assert SECRET not in err + stdout
    assert snapshot(out) == {}


# case -> (edit of the shipped arm's URDF, the fragment whose line the message names, fragments of the message)
MODEL_CASES = {
    "second parent (loop)": (
        _at_end('<joint name="loop_joint" type="fixed"><parent link="link_4"/><child link="link_2"/></joint>'),
        '<joint name="loop_joint"',
        ("joint 'loop_joint'", "link 'link_2'", "'joint_2'", "a URDF must be a tree"),
    ),
    "duplicated link": (
        _at_end('<link name="link_3"/>'),
        '<link name="link_3"/>',
        ("link 'link_3' is defined twice",),
    ),
    "nan origin xyz": (
        _in_joint("joint_2", 'xyz="0.35000000000000003 0.0 0.675"', 'xyz="0.35 nan 0.675"'),
        'xyz="0.35 nan 0.675"',
        ("joint 'joint_2'", "field 'origin xyz'", "not three finite numbers"),
    ),
    "duplicated attribute": (
        _in_joint("joint_4", "<origin ", '<origin rpy="0.5 0 0" '),
        '<origin rpy="0.5 0 0" ',
        ("not well-formed XML", "Attribute rpy redefined"),
    ),
}


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "data.csv"
    code, _, err = run("simulate", "--poses", 12, "--split", "--seed", 3, "-o", path, "-q")
    assert code == 0, err
    return path


@pytest.mark.parametrize("case", sorted(MODEL_CASES))
def test_a_urdf_model_that_is_not_a_finite_well_formed_tree_is_refused(
    case: str, simulated: Path, tmp_path: Path
) -> None:
    shutil.copy(DATA_DIR / "kr210_r2700.mdh.yaml", tmp_path / "arm.mdh.yaml")
    original = (DATA_DIR / "kr210_r2700.urdf").read_text(encoding="utf-8")
    edit, marker, fragments = MODEL_CASES[case]
    text = edit(original)
    assert text != original and text.count(marker) == 1
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    with _deadline(5.0):
        code, _, err = run("identify", "--model", urdf, "--data", simulated, "--out", out, "-q")
    assert code == 1
    one_error_line(err, f"{urdf}, line {_line_of(text, marker)}", *fragments)
    assert snapshot(out) == {}


class _CountedLookups(dict):
    """The child link -> parent joint map of the tree check, counting its look-ups; over ``budget`` it raises."""

    def __init__(self, items: dict, budget: int) -> None:
        super().__init__(items)
        self.lookups, self.budget = 0, budget

    def _count(self) -> None:
        self.lookups += 1
        if self.lookups > self.budget:
            raise _Hung(f"the loop check looked up more than {self.budget} parent joints")

    def __contains__(self, key: object) -> bool:
        self._count()
        return super().__contains__(key)

    def __getitem__(self, key: str):
        self._count()
        return super().__getitem__(key)


# where the loop is -> (the extra links, the extra joints, the joint named as closing it, its link path)
_LOOPS = {
    "through the whole chain": (
        "",
        '<joint name="back" type="fixed"><parent link="l{n}"/><child link="l0"/></joint>',
        "back",
        r"l{n} -> l0",
    ),
    "after the chain": (
        '<link name="a"/><link name="b"/>',
        '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
        '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>',
        "ba",
        "b -> a",
    ),
}


@pytest.mark.parametrize("where", sorted(_LOOPS))
def test_a_loop_in_a_long_chain_is_refused_at_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str) -> None:
    """Refused by the XML tree check, before yourdfpy reads the file, after a few look-ups per link.

    Work is counted, not timed: a check that walks up from every link to the root makes
    n^2 / 2 look-ups (4.5 million at n = 3000) before it finds a loop after the chain, and
    a loop made the first checks spin for ever.
    """
    import yourdfpy

    from mdhcal.model import _urdf_tree
    from mdhcal.model.extract import extract_mdh

    n = 3000
    extra_links, extra_joints, closing, path = (part.format(n=n) for part in _LOOPS[where])
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1)) + extra_links
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
        for k in range(1, n + 1)
    )
    urdf = tmp_path / "long.urdf"
    urdf.write_text(f'<robot name="long">{links}\n{joints}{extra_joints}\n</robot>\n', encoding="utf-8")
    n_links = n + 1 + extra_links.count("<link")
    checks: list[_CountedLookups] = []
    check_no_loop = _urdf_tree._check_no_loop

    def counted(links, parent_joint, edges) -> None:
        checks.append(_CountedLookups(parent_joint, budget=4 * n_links))
        check_no_loop(links, checks[-1], edges)

    def not_reached(*args, **kwargs):
        raise AssertionError("yourdfpy read a URDF that the tree check should have refused")

    monkeypatch.setattr(_urdf_tree, "_check_no_loop", counted)
    monkeypatch.setattr(yourdfpy.URDF, "load", not_reached)
    with pytest.raises(InputError, match=rf"line {n + 2}: joint '{closing}' \({path}\) closes a loop"):
        extract_mdh(urdf, "l0", f"l{n}")
    # every link walked over once (a membership test and a look-up each), then the loop itself once
    assert len(checks) == 1 and n_links <= checks[0].lookups <= 4 * n_links


def test_a_robot_built_in_memory_is_checked_too(tmp_path: Path) -> None:
    import numpy as np
    import yourdfpy

    from mdhcal.model import Robot
    from mdhcal.model.extract import extract_mdh

    def joint(name: str, parent: str, child: str) -> yourdfpy.Joint:
        return yourdfpy.Joint(name=name, type="revolute", parent=parent, child=child, axis=np.array([0.0, 0.0, 1.0]))

    links = [yourdfpy.Link(name=n) for n in ("a", "b", "c")]
    loop = yourdfpy.Robot(
        name="loop", links=links, joints=[joint("j1", "a", "b"), joint("j2", "b", "c"), joint("j3", "c", "a")]
    )
    with _deadline(5.0), pytest.raises(ModelError, match=r"URDF 'loop': joint 'j3' \(c -> a\) closes a loop"):
        extract_mdh(yourdfpy.URDF(robot=loop, build_scene_graph=False, load_meshes=False), "a", "c")

    text = '<robot name="r"><link name="a"/><link name="b"/><link name="a"/></robot>'
    urdf = tmp_path / "r.urdf"
    urdf.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=rf"{re.escape(str(urdf))}, line 1: link 'a' is defined twice"):
        Robot.from_urdf(urdf)  # Pinocchio's own parser is not reached
