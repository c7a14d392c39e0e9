"""Result folders written as one whole, consistent set, whatever is interrupted or full.

A command that writes results (``coordlearn run``, ``reproduce``) holds its output folder
through a :class:`ResultFolder`:

1. **Checked first.**  Before any work the target must be a new folder, an empty one, or an
   earlier result folder (one that holds only the result files of :data:`RESULT_FILES`), so
   that ``--out ""``, ``--out /`` or ``--out ~`` can never have their files replaced.
2. **Locked.**  An exclusive lock (``flock`` on ``.<name>.lock`` beside the target) is held
   from the start to the end; a second writer of the same folder is refused at once, with
   the first writer's process id.  The kernel drops the lock when its process dies, even by
   SIGKILL.
3. **Written aside, swapped in.**  The files go into a temporary sibling folder
   (``.<name>.tmp-<pid>``); only when every file is complete does the folder replace the
   target, by one atomic exchange of the two folders (Linux ``renameat2``), or, where that is
   not available, by two renames whose interruption the next writer repairs.  A reader sees
   the old set or the new set, never a mix.
4. **Cleaned.**  Temporary folders of writers that were killed are removed by the next writer
   (it holds the lock, so nobody else can be using them).

Errors (no space left, permissions) become one :class:`OutputError` that names the target
and the file, and says that the target is unchanged.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType

#: What a result folder may hold (and what an earlier result folder is recognised by).
RESULT_FILES = (
    "summary.csv",
    "runs.csv",
    "curves.csv",
    "independent_degrees.csv",
    "trajectories.csv",
    "transitions.csv",
    "MANIFEST.csv",  # the SHA-256 and rows of the others (coordlearn.experiment.manifest)
)


class OutputError(OSError):
    """The output folder cannot be used or written (one line for the command line)."""


def _is_leftover(name: str) -> bool:
    # the per-file temporaries of earlier versions (".curves.csv.abc123.tmp")
    return name.startswith(".") and name.endswith(".tmp")


def check_target(folder: str | Path) -> Path:
    """The target folder, if it may be (re)written: new, empty, or an earlier result folder."""
    if not str(folder).strip():
        raise OutputError("--out must name a folder, got an empty name")
    target = Path(folder).expanduser()
    for above in target.parents:
        if above.exists() and not above.is_dir():
            raise OutputError(f"cannot write to {target}: {above} is a file, not a folder")
    if target.exists() or target.is_symlink():
        if not target.is_dir() or target.is_symlink():
            raise OutputError(f"cannot write results to {target}: it is not a folder")
        foreign = sorted(
            p.name
            for p in target.iterdir()
            if p.name not in RESULT_FILES and not _is_leftover(p.name)
        )
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise OutputError(
                f"{target} holds other files than results ({shown}); name a new "
                "or empty folder, or an earlier result folder"
            )
    return target


@contextlib.contextmanager
def writer_lock(target: Path) -> Iterator[None]:
    """Hold the exclusive lock on ``target`` (``.<name>.lock`` beside it) or refuse at once."""
    parent = target.parent
    lock = parent / f".{target.name}.lock"
    try:
        parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise OutputError(
                    f"{target} is being written by another coordlearn (process {holder}); "
                    "wait for it to finish or choose another --out"
                ) from None
            # the holder before us removes the file as it lets go: lock the file on disk
            if lock.exists() and os.stat(lock).st_ino == os.fstat(fd).st_ino:
                break
            os.close(fd)
    except OSError as exc:
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write to {target}: {exc.strerror or exc}") from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        lock.unlink(missing_ok=True)  # while still holding it, so no file is left behind
        os.close(fd)


def exchange(a: Path, b: Path) -> bool:
    """Swap two folders atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False if the
    system or file system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(a))


class ResultFolder:
    """One result folder written as a whole (see the module docstring); use with ``with``."""

    def __init__(self, folder: str | Path) -> None:
        self.target = check_target(folder)
        self.tmp = self.target.parent / f".{self.target.name}.tmp-{os.getpid()}"
        self._lock: contextlib.ExitStack | None = None
        self.committed = False

    def __enter__(self) -> ResultFolder:
        stack = contextlib.ExitStack()
        stack.enter_context(writer_lock(self.target))
        self._lock = stack
        try:
            self._clean_stale()
            check_target(self.target)  # again, now that nobody else can change it
            self.tmp.mkdir()
        except BaseException:
            stack.close()
            raise
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        try:
            if not self.committed:
                shutil.rmtree(self.tmp, ignore_errors=True)
        finally:
            if self._lock is not None:
                self._lock.close()

    def _clean_stale(self) -> None:
        parent, name = self.target.parent, self.target.name
        olds = sorted(parent.glob(f".{name}.old-*"))
        if not self.target.exists() and olds:
            # a writer was killed between its two renames: its old set is the last whole one
            olds[-1].rename(self.target)
            olds = olds[:-1]
        for stale in [*parent.glob(f".{name}.tmp-*"), *olds]:
            shutil.rmtree(stale, ignore_errors=True)

    def path(self, name: str) -> Path:
        """Where to write the file ``name`` of the new set."""
        return self.tmp / name

    def write_text(self, name: str, text: str) -> Path:
        """Write one file of the new set (created with the umask's permissions)."""
        path = self.path(name)
        try:
            with open(path, "w", newline="", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            raise OutputError(
                f"cannot write {self.target / name}: {exc.strerror or exc}; "
                f"{self.target} is unchanged"
            ) from None
        return self.target / name

    def commit(self) -> None:
        """Put the new set in place of the target, in one step a reader can trust."""
        try:
            if not self.target.exists():
                self.tmp.rename(self.target)
            elif exchange(self.tmp, self.target):
                shutil.rmtree(self.tmp)  # now holds the old set
            else:
                old = self.target.parent / f".{self.target.name}.old-{os.getpid()}"
                self.target.rename(old)
                self.tmp.rename(self.target)
                shutil.rmtree(old)
        except OSError as exc:
            raise OutputError(f"cannot replace {self.target}: {exc.strerror or exc}") from None
        self.committed = True
