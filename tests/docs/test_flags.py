"""Every ``mdhcal COMMAND --flag`` named in README.md and docs/ is a flag of that command."""

from __future__ import annotations

import argparse
import re

import pytest

from mdhcal.cli import build_parser, flags

from ..doc_sessions import PAGES, ROOT

# a command line as the pages write it: in a code span, a code block line, or a table cell
_CALL = re.compile(r"mdhcal ([a-z][a-z-]+)((?:\\\||[^`|;&\n])*)")
_FLAG = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")


def _flags() -> dict[str, set[str]]:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():  # each command's flags, built as when it is chosen
        flags.add(name, sub)
    return {name: set(sub._option_string_actions) for name, sub in commands.choices.items()}


def _named() -> list[tuple[str, str, str]]:
    """(where, command, flag) for every flag the pages put after ``mdhcal COMMAND``."""
    found = []
    for page in PAGES:
        for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), start=1):
            for call in _CALL.finditer(line):
                for flag in _FLAG.findall(call.group(2)):
                    found.append((f"{page.relative_to(ROOT)}:{number}", call.group(1), flag))
    return found


def test_the_pages_name_flags_at_all() -> None:
    named = _named()
    assert len(named) > 100 and {c for _, c, _ in named} >= {"identify", "validate", "compensate", "simulate"}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_flag_a_page_names_exists(page) -> None:
    flags = _flags()
    where = str(page.relative_to(ROOT))
    wrong = [
        f"{at}: mdhcal {command} {flag}"
        for at, command, flag in _named()
        if at.startswith(where + ":") and command in flags and flag not in flags[command]
    ]
    unknown = [
        f"{at}: mdhcal {command}" for at, command, _ in _named() if at.startswith(where + ":") and command not in flags
    ]
    assert not wrong and not unknown, wrong + unknown
