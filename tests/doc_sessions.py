"""Test harness: the shell sessions and Python snippets of README.md and docs/*.md, run and compared.

A *session* is a ```` ```text ```` or ```` ```console ```` block whose first line starts with
``$ ``: each ``$ `` line is a command (run by bash in the page's folder, standard error
merged into standard output), and the lines under it are what it prints. A *snippet* is
a ```` ```python ```` block; when the next block is a ```` ```text ```` block that is not a
session, that block is what the snippet prints. ```` ```bash ```` blocks are instructions
(installing, a live server) and are not run.

In the printed lines:
- a line ``...`` stands for any number of lines (none included);
- a line ending in `` ...`` matches any line that starts with the text before it;
- a number written ``~13.1`` depends on the machine (a time, a rate, a round-off residual such as
  ``~5.0e-09``): any number matches;
- a number written ``9.97089703..`` is cut where round-off starts: any number that begins with those
  digits matches.
Every page runs in one empty folder, its blocks in order, so a later block uses the files
an earlier one wrote.
"""

from __future__ import annotations

import functools
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))
_FENCE = re.compile(r"^(\s*)```(\{[\w-]+\}|\w*)\s*$")
_MACHINE_NUMBER = re.compile(r"~[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
_CUT_NUMBER = re.compile(r"(?<![\w.])([-+]?\d+\.\d+)\.\.(?!\.)")


@dataclass(frozen=True)
class Block:
    """One fenced block: its language, the line of its first text line (1-based) and its lines."""

    language: str
    line: int
    lines: tuple[str, ...]

    @property
    def is_session(self) -> bool:
        return self.language in ("text", "console") and bool(self.lines) and self.lines[0].startswith("$ ")


@dataclass(frozen=True)
class Step:
    """A command or a snippet, where it is written, and what the page says it prints."""

    page: Path
    line: int
    kind: str  # "shell" or "python"
    code: str
    expected: tuple[str, ...]

    @property
    def expected_failure(self) -> bool:
        """A command the page shows refused (its printed lines hold the error line)."""
        return any(line.startswith("mdhcal: error") for line in self.expected)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a Markdown page, in order (a fence indented in a list item too, its lines dedented)."""
    found: list[Block] = []
    language, start, body, indent = None, 0, [], ""
    for number, text in enumerate(page.read_text(encoding="utf-8").splitlines(), start=1):
        fence = _FENCE.match(text)
        if language is None and fence:
            indent, language, start, body = fence.group(1), fence.group(2), number + 1, []
        elif language is not None and text.strip() == "```":
            found.append(Block(language, start, tuple(body)))
            language = None
        elif language is not None:
            body.append(text[len(indent) :] if text.startswith(indent) else text)
    return found


def steps(page: Path) -> list[Step]:
    """The commands and snippets of a page, each with its expected output."""
    found: list[Step] = []
    page_blocks = blocks(page)
    for k, block in enumerate(page_blocks):
        if block.is_session:
            line, command = block.line, []
            for offset, text in enumerate(block.lines):
                if text.startswith("$ "):
                    if command:
                        found.append(Step(page, line, "shell", command[0], tuple(command[1:])))
                    line, command = block.line + offset, [text[2:]]
                else:
                    command.append(text)
            found.append(Step(page, line, "shell", command[0], tuple(command[1:])))
        elif block.language == "python":
            after = page_blocks[k + 1] if k + 1 < len(page_blocks) else None
            prints = after is not None and after.language == "text" and not after.is_session
            found.append(Step(page, block.line, "python", "\n".join(block.lines), after.lines if prints else ()))
    return found


def run(step: Step, folder: Path, timeout: float = 600.0) -> str:
    """What a step prints, run in ``folder`` (standard error merged, in the order written)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1", "COLUMNS": "120"}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    if step.kind == "shell":
        command = ["bash", "-o", "pipefail", "-c", step.code]
    else:
        command = [sys.executable, "-c", step.code]
    done = subprocess.run(
        command, cwd=folder, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout
    )
    if done.returncode != 0 and not step.expected_failure:
        raise AssertionError(f"{step.where}: exit {done.returncode}\n$ {step.code}\n{done.stdout[-3000:]}")
    return done.stdout


def _literal(text: str) -> str:
    """``text`` as a pattern, with its cut numbers (``9.97089703..``) matching any further digits."""
    pieces = _CUT_NUMBER.split(text)  # literal, number, literal, number, ...
    return "".join(re.escape(p) + r"\d*" if k % 2 else re.escape(p) for k, p in enumerate(pieces))


def _pattern(expected: str) -> re.Pattern[str]:
    text = expected[:-4] if expected.endswith(" ...") else expected
    parts = _MACHINE_NUMBER.split(text)
    body = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?".join(_literal(p) for p in parts)
    return re.compile(body + (".*" if expected.endswith(" ...") else "") + r"\s*")


def matches(expected: tuple[str, ...], printed: list[str]) -> bool:
    """Whether the printed lines are what the page shows, with its elisions."""
    patterns = [None if e.strip() == "..." else _pattern(e.rstrip()) for e in expected]

    @functools.cache
    def match(i: int, j: int) -> bool:
        if i == len(patterns):
            return j == len(printed)
        if patterns[i] is None:
            return any(match(i + 1, k) for k in range(j, len(printed) + 1))
        return j < len(printed) and patterns[i].fullmatch(printed[j].rstrip()) is not None and match(i + 1, j + 1)

    return match(0, 0)
