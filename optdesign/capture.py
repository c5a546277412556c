"""Output that native code writes to the terminal, captured instead of shown.

CasADi's warnings (``CasADi - WARNING("nlp_sqp:nlp_fg failed: Inf detected ...")``) go through
Python's ``sys.stdout``/``sys.stderr``, and qpOASES's licence banner is written by C++ straight
to file descriptors 1 and 2, which ``contextlib.redirect_stdout`` does not see.
:func:`native_output` catches both for the duration of a block -- the Python streams into a
buffer, the descriptors into one temporary file per process -- and hands back what was written,
so that a solve can put it into its message (and ``--debug`` into the log) instead of on the
user's terminal.
"""
from __future__ import annotations

import atexit
import contextlib
import io
import os
import sys
import tempfile
import threading

_LOCK = threading.Lock()
_SINK: dict[int, object] = {}
#: lines that say nothing about the solve (qpOASES prints its licence on every new memory)
_BANNER = ("qpOASES", "Copyright (C)", "Christian Kirches", "GNU Lesser General Public", "useful, but WITHOUT",
           "of MERCHANTABILITY", "See the GNU Lesser")


def _sink():
    pid = os.getpid()
    if pid not in _SINK:  # one file per process (a forked or spawned worker makes its own)
        _SINK.clear()
        _SINK[pid] = tempfile.TemporaryFile(mode="w+b")
        atexit.register(_SINK[pid].close)
    return _SINK[pid]


class Captured:
    """What a :func:`native_output` block captured: ``text`` (banners dropped) after the block."""

    text = ""

    @property
    def lines(self) -> list[str]:
        return [line for line in self.text.splitlines() if line.strip()]

    def summary(self, limit: int = 160) -> str:
        """A short account for a message: the number of lines and the first one."""
        lines = self.lines
        if not lines:
            return ""
        first = " ".join(lines[0].split())[:limit]
        more = f" (+{len(lines) - 1} more)" if len(lines) > 1 else ""
        return f"solver output: {first}{more}"


@contextlib.contextmanager
def native_output():
    """Capture what native code writes to stdout and stderr inside the block.

    Nested blocks and other threads share the capture (the descriptors are per process); the
    outermost block restores the terminal.
    """
    cap = Captured()
    if not _LOCK.acquire(blocking=False):  # already capturing (nested, or another thread): share it
        yield cap
        return
    try:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (ValueError, OSError):
            pass
        fd = _sink().fileno()
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        saved = os.dup(1), os.dup(2)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        # CasADi writes its warnings through Python's sys.stdout/sys.stderr, C++ libraries to the descriptors
        py = io.StringIO()
        try:
            with contextlib.redirect_stdout(py), contextlib.redirect_stderr(py):
                yield cap
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            end = os.lseek(fd, 0, os.SEEK_END)
            if end:
                os.lseek(fd, 0, os.SEEK_SET)
                chunks, left = [], end
                while left > 0:
                    chunk = os.read(fd, left)
                    if not chunk:
                        break
                    chunks.append(chunk)
                    left -= len(chunk)
                raw = b"".join(chunks).decode(errors="replace")
            else:
                raw = ""
            raw += py.getvalue()
            cap.text = "\n".join(line for line in raw.splitlines()
                                 if line.strip() and not line.lstrip().startswith(_BANNER))
    finally:
        _LOCK.release()
