"""Reading a text file as UTF-8, with an error that says where the first bad byte is; values short in errors."""

from __future__ import annotations

from pathlib import Path

from .exceptions import InputError


def read_text(path: str | Path, *, encoding: str = "utf-8") -> str:
    """The text of ``path``; a file that is not UTF-8 is an :class:`InputError` naming the line and byte.

    Args:
        path: The file.
        encoding: ``utf-8`` or ``utf-8-sig`` (a leading byte-order mark is dropped).

    Raises:
        InputError: when the file cannot be read or is not UTF-8 text (binary, UTF-16, Latin-1, ...).
    """
    return decode_text(read_bytes(path), path, encoding=encoding)


def read_bytes(path: str | Path) -> bytes:
    """The bytes of the file ``path``.

    Raises:
        InputError: when it cannot be read; a folder is named as one (the file inside it is meant).
    """
    path = Path(path)
    if path.is_dir():
        raise InputError("is a folder, not a file: give the file inside it", path=path)
    try:
        return path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=path) from err


def decode_text(data: bytes, path: str | Path | None, *, encoding: str = "utf-8") -> str:
    """``data`` decoded as UTF-8, or an :class:`InputError` naming the line and byte of the first bad byte."""
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        hint = " (UTF-16?)" if data[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise InputError(
            f"not UTF-8 text{hint}: byte 0x{data[err.start]:02x} at byte {column} of the line (save the file as UTF-8)",
            path=path,
            line=line,
        ) from None


def brief(value: object, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters with `` ...`` (a whole array does not belong in an error)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 4].rstrip() + " ..."


__all__ = ["brief", "decode_text", "read_text"]
