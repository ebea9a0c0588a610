"""Reading a text file as UTF-8, with an error that says where the first bad byte is; values short in errors."""

from __future__ import annotations

import os
from pathlib import Path

from .exceptions import ECHO_LIMIT, InputError, clipped


def as_path(value: object, name: str) -> Path:
    """``value``, a ``str`` or an ``os.PathLike`` of one, as a :class:`~pathlib.Path`.

    Raises:
        InputError: naming the argument ``name``, for anything else (None, a number, bytes, a list):
            pathlib's TypeError named neither.
    """
    if isinstance(value, str) or (isinstance(value, os.PathLike) and isinstance(os.fspath(value), str)):
        return Path(value)
    raise InputError(f"expected a path (a str or pathlib.Path), got {brief(value)}", field=name)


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


def file_sha256(path: str | Path) -> str:
    """SHA-256 of the bytes of the file ``path``, read a MB at a time (a million-row file is not held twice)."""
    import hashlib

    digest = hashlib.sha256()
    with Path(path).open("rb") as stream:
        for chunk in iter(lambda: stream.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def decode_text(data: bytes, path: str | Path | None, *, encoding: str = "utf-8") -> str:
    """``data`` decoded as UTF-8, or an :class:`InputError` naming the line and byte of the first bad byte.

    ASCII text in UTF-16 without a byte-order mark is valid UTF-8 with a NUL byte beside each character:
    NUL bytes are refused, with the encoding their pattern shows.
    """
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        hint = " (UTF-16?)" if data[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise InputError(
            f"not UTF-8 text{hint}: byte 0x{data[err.start]:02x} at byte {column} of the line (save the file as UTF-8)",
            path=path,
            line=line,
        ) from None
    nul = data.find(b"\0")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise InputError(f"not UTF-8 text: {_nul_text(data)} (save the file as UTF-8)", path=path, line=line)
    return text


def _nul_text(data: bytes) -> str:
    """What NUL bytes in a text file say about its encoding: UTF-16BE or LE without a byte-order mark, or binary."""
    head = data[:4096]
    even, odd = head[0::2], head[1::2]
    if even.count(0) > 0.9 * len(even) and odd.count(0) < 0.1 * len(odd):
        return "NUL bytes before each character: the file looks like UTF-16BE text without a byte-order mark"
    if odd.count(0) > 0.9 * len(odd) and even.count(0) < 0.1 * len(even):
        return "NUL bytes after each character: the file looks like UTF-16LE text without a byte-order mark"
    return "NUL bytes: the file is binary, or text in another encoding (UTF-16, UTF-32)"


def brief(value: object, limit: int = ECHO_LIMIT) -> str:
    """``repr(value)``, cut to about ``limit`` characters with `` ...`` (a whole array does not belong in an error)."""
    return clipped(repr(value), limit)


__all__ = ["ECHO_LIMIT", "as_path", "brief", "clipped", "decode_text", "read_text"]
