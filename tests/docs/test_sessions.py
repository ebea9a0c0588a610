"""Every shell session and Python snippet of README.md and docs/ runs, and prints what the page shows.

The rules of a session (``...`` elisions, ``~`` machine figures) are in tests/doc_sessions.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ..doc_sessions import PAGES, ROOT, matches, run, steps

RUN_PAGES = [p for p in PAGES if steps(p)]


@pytest.mark.slow  # every session of the documentation (a demo, several calibrations): minutes
@pytest.mark.parametrize("page", RUN_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_session_of_the_page_prints_what_it_shows(page: Path, tmp_path: Path) -> None:
    wrong = []
    for step in steps(page):
        printed = run(step, tmp_path).splitlines()
        if step.expected and not matches(step.expected, printed):
            wrong.append(
                f"{step.where}: $ {step.code}\n  page:\n    "
                + "\n    ".join(step.expected)
                + "\n  printed:\n    "
                + "\n    ".join(printed[:80])
            )
    assert not wrong, "\n\n".join(wrong)
