"""What the command line writes on stderr: one line per error or warning, of bounded length.

:func:`one_line` makes an error or warning line; :func:`library_warnings` turns
the log records of the libraries mdhcal uses (yourdfpy logs through
:mod:`logging` while it reads a URDF) into ``mdhcal: warning: ...`` lines, one
per record, instead of Python's raw multi-line log output, and Python's own
warnings (numpy's ``RuntimeWarning``) the same way.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import warnings
from collections.abc import Iterator

MESSAGE_LIMIT = 300  # characters of an error line; longer values are cut with an ellipsis
ELLIPSIS = " ..."
LIBRARY_LOGGERS = ("yourdfpy",)


def one_line(head: str, body: str = "", limit: int = MESSAGE_LIMIT) -> str:
    """``head + body`` with its whitespace collapsed to single spaces, the message at most about ``limit``.

    A longer text keeps the whole of ``head`` (``mdhcal: error: file, line N, field 'x': ``) and the
    start of ``body``, cut at a word after about ``limit`` characters and ended with `` ...``.
    """
    head = " ".join(head.split()) + (" " if head[-1:].isspace() else "")
    text = head + " ".join(body.split())
    if len(text) <= len(head) + limit:
        return text
    cut = len(head) + limit - len(ELLIPSIS)  # the limit is the message's: the file, line and field stay whole
    space = text.rfind(" ", len(head) + 40, cut + 1)
    return text[: space if space > 0 else cut].rstrip(" ,;:") + ELLIPSIS


class _WarningLines(logging.Handler):
    """Each record as one ``mdhcal: warning: <logger>: <message>`` line on the current stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            message = record.getMessage()
        except Exception:  # a record whose arguments do not fit its format
            message = str(record.msg)
        print(one_line(f"mdhcal: warning: {record.name}: ", message), file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    """A Python warning (numpy's RuntimeWarning, ...) as one line, without the source line under it."""
    print(one_line(f"mdhcal: warning: {category.__name__}: ", str(message)), file=sys.stderr)


@contextlib.contextmanager
def library_warnings(level: int = logging.WARNING) -> Iterator[None]:
    """Within the block, the libraries' log records of ``level`` and above and Python's warnings print as
    one-line ``mdhcal: warning: ...`` (deprecations, which are for developers, not at all)."""
    handler = _WarningLines(level)
    saved = []
    for name in LIBRARY_LOGGERS:
        logger = logging.getLogger(name)
        saved.append((logger, logger.propagate))
        logger.addHandler(handler)
        logger.propagate = False
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            for developers_only in (DeprecationWarning, PendingDeprecationWarning):
                warnings.simplefilter("ignore", developers_only)
            yield
    finally:
        for logger, propagate in saved:
            logger.removeHandler(handler)
            logger.propagate = propagate


__all__ = ["ELLIPSIS", "MESSAGE_LIMIT", "library_warnings", "one_line"]
