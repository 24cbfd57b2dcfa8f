"""Reading input files within bounds: the path argument's type, regular files only, a size limit checked before
reading and enforced while reading.

Every file pingrasp reads (grasp, target and slide files, URDFs) goes through :func:`read_bounded`, so that a
hostile path cannot make it block (a FIFO, a terminal), read forever (``/dev/zero`` reports size 0) or read
gigabytes (a huge file): the file must be a regular file of at most ``limit`` bytes, and no more than
``limit + 1`` bytes are ever read (a file that grows while it is read is refused too). Problems raise the
caller's error type (a :class:`~pingrasp.errors.PingraspError` subclass) with a message naming the file.
This module imports nothing else from pingrasp but :mod:`pingrasp.errors` (the hand layer uses it too).
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from ..errors import GraspFileError

__all__ = ["input_path", "read_bounded"]


def input_path(path, what: str = "grasp file", error: type = GraspFileError) -> Path:
    """``path`` (str, bytes or path-like) as a :class:`~pathlib.Path`; other types and NUL bytes raise ``error``.

    Examples
    --------
    >>> input_path(b"grasp.yaml").name
    'grasp.yaml'
    >>> input_path(None)
    Traceback (most recent call last):
    ...
    pingrasp.errors.GraspFileError: the grasp file must be a path (str or path-like), got None
    """
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, (str, os.PathLike)):
        raise error(f"the {what} must be a path (str or path-like), got {path!r:.80}")
    try:
        text = os.fspath(path)
    except TypeError as exc:
        raise error(f"the {what} must be a path (str or path-like), got {path!r:.80} ({exc})") from None
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if "\0" in text:
        raise error(f"the {what} path {text!r:.80} contains a NUL character")
    if not text:
        raise error(f"the {what} path is empty")
    return Path(text)


def _os_reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "the path is too long"
    if exc.errno == errno.ELOOP:
        return "too many levels of symbolic links"
    return exc.strerror or str(exc)


def read_bounded(path, limit: int, what: str = "grasp file", error: type = GraspFileError) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (module docstring); ``error`` for anything else.

    Examples
    --------
    >>> read_bounded("/dev/zero", 1000)
    Traceback (most recent call last):
    ...
    pingrasp.errors.GraspFileError: /dev/zero is not a regular file (a character device); give a grasp file
    """
    path = input_path(path, what, error)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except OSError as exc:
        raise error(f"cannot read {what} {str(path)[:200]}: {_os_reason(exc)}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{path} is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a character device" if stat.S_ISCHR(st.st_mode)
                else "a block device" if stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
                else "a special file")
        raise error(f"{path} is not a regular file ({kind}); give a {what}")
    if st.st_size > limit:
        raise error(f"{path.name} is {st.st_size / 1e6:.1f} MB; a {what} may be at most {limit / 1e6:g} MB")
    try:
        # O_NONBLOCK: should the path be swapped for a FIFO after the check above, open() still returns at once
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise error(f"{path} is not a regular file; give a {what}")
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {_os_reason(exc)}") from None
    if len(data) > limit:
        raise error(f"{path.name} is larger than {limit / 1e6:g} MB, the limit for a {what}")
    return data
