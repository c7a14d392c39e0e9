"""Small input files read safely: a map file, a grid file.

A user may point the package at any path.  :func:`read_small_file` reads only a regular file
of at most ``limit`` bytes: a directory, FIFO, device or socket is refused before it is
opened for reading (a FIFO is never waited for, ``/dev/zero`` never read without end), the
file that was opened is checked again (the path may change in between), and no more than
``limit + 1`` bytes are read (the file may grow).  Each refusal is a :class:`FileRefused`
whose reason the caller words for its own file kind.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path


class FileRefused(ValueError):
    """A file that is not read: ``kind`` (``a FIFO``, ``a directory``, ...) when it is not a
    regular file, else ``size`` (its bytes, or None when it grew past the limit while being
    read) above ``limit``."""

    def __init__(
        self, path: Path, *, kind: str | None = None, size: int | None = None, limit: int = 0
    ) -> None:
        self.path, self.kind, self.size, self.limit = path, kind, size, limit
        super().__init__(f"{path}: {kind}" if kind else f"{path}: over {limit} bytes")


def not_regular(mode: int) -> str | None:
    """What a file that is not a regular file is (None for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    for test, kind in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "a special file"


def check_small_file(path: Path, info: os.stat_result, limit: int) -> None:
    """Refuse what is not a regular file or is over ``limit`` bytes, before reading."""
    kind = not_regular(info.st_mode)
    if kind is not None:
        raise FileRefused(path, kind=kind)
    if info.st_size > limit:
        raise FileRefused(path, size=info.st_size, limit=limit)


def stat_small_file(path: Path, limit: int) -> os.stat_result:
    """``os.stat`` of ``path``, refused as :func:`check_small_file` says.

    Raises:
        OSError: the path cannot be looked at (missing, no permission, ...).
        FileRefused: not a regular file, or over ``limit`` bytes.
    """
    info = os.stat(path)
    check_small_file(path, info, limit)
    return info


def read_small_file(path: Path, limit: int) -> bytes:
    """The bytes of ``path``, a regular file of at most ``limit`` bytes.

    Raises:
        OSError: the file cannot be looked at or opened.
        FileRefused: not a regular file, or more than ``limit`` bytes (``size`` None when
            the file grew past the limit after it was looked at).
    """
    stat_small_file(path, limit)  # a FIFO is refused here, before open() could wait for a writer
    # O_NONBLOCK: should the path turn into a FIFO between stat and open, open still returns.
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    with os.fdopen(fd, "rb") as f:
        check_small_file(path, os.fstat(f.fileno()), limit)  # what was opened, not looked at
        data = f.read(limit + 1)
    if len(data) > limit:
        raise FileRefused(path, size=None, limit=limit)
    return data


__all__ = ["FileRefused", "check_small_file", "not_regular", "read_small_file", "stat_small_file"]
