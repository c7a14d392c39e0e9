"""Result folders written as one whole, consistent set, whatever is interrupted or full.

A command that writes results (``coordlearn run``, ``reproduce``) holds its output folder
through a :class:`ResultFolder`:

0. **One path.**  The target is resolved once (:func:`resolve_target`: ``~``, relative parts
   and symbolic links), and everything below uses that path, so a symlink to a folder meets
   the same lock as the folder itself.
1. **Checked first.**  Before any work the target must be a new folder, an empty one, or an
   earlier result folder (one that holds only the result files of :data:`RESULT_FILES`, or
   the files of the command's own kind), so that ``--out ""``, ``--out /`` or ``--out ~`` can
   never have their files replaced.
2. **Locked.**  An exclusive lock (``flock`` on ``.<name>.lock`` beside the target) is held
   from the start to the end; a second writer of the same folder is refused at once, with
   the first writer's process id.  The kernel drops the lock when its process dies, even by
   SIGKILL.  The lock file is opened without following links and must be a regular file of
   one link, so a link planted where it goes is refused and its target left untouched.
3. **Written aside, swapped in.**  The files go into a temporary sibling folder
   (``.<name>.tmp-<pid>``); only when every file is complete does the folder replace the
   target, by one atomic exchange of the two folders (Linux ``renameat2``), or, where that is
   not available, by two renames whose interruption the next writer repairs.  A reader sees
   the old set or the new set, never a mix.
4. **Cleaned.**  Temporary folders of writers that were killed are removed by the next writer
   (it holds the lock, so nobody else can be using them); only folders that carry this
   program's marker file (:data:`MARKER`, written as the folder is made) are ever removed.

The other writers (``sweep``, ``identify``, ``carry``, ``seal``/``repair``) take their folder
through :func:`claim`: the same path, checks and lock, and a probe that the folder and its
parent can be written, before the first run.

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
import stat
from collections.abc import Iterator, Sequence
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


#: The marker file of this program's own temporary folders: only those are ever removed.
MARKER = ".coordlearn-swap"


class OutputError(OSError):
    """The output folder cannot be used or written (one line for the command line)."""


def resolve_target(folder: str | Path) -> Path:
    """The one path of a writer's target: ``folder`` with ``~``, relative parts and symbolic
    links resolved, once (every check, the lock and the swap then use it).  An empty name is
    refused (OutputError)."""
    if not str(folder).strip():
        raise OutputError("--out must name a folder, got an empty name")
    try:
        return Path(folder).expanduser().resolve()
    except (OSError, RuntimeError) as exc:  # a loop of symbolic links
        raise OutputError(f"cannot write to {folder}: {exc}") from None


def ours(folder: Path) -> bool:
    """``folder`` is a temporary folder of this program (a real folder holding :data:`MARKER`)."""
    return folder.is_dir() and not folder.is_symlink() and (folder / MARKER).is_file()


def mark(folder: Path) -> None:
    """Put this program's marker into ``folder`` (made by this program)."""
    fd = os.open(folder / MARKER, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW, 0o666)
    os.close(fd)


def _is_leftover(name: str) -> bool:
    # the per-file temporaries of earlier versions (".curves.csv.abc123.tmp"), and the marker
    # an old set gets just before the fallback swap renames it away
    return (name.startswith(".") and name.endswith(".tmp")) or name == MARKER


def check_target(folder: str | Path, files: Sequence[str] = RESULT_FILES) -> Path:
    """The resolved target folder (:func:`resolve_target`), if it may be (re)written: new,
    empty, or an earlier result folder (holding only ``files``, the command's own kind)."""
    target = resolve_target(folder)
    for above in target.parents:
        if above.exists() and not above.is_dir():
            raise OutputError(f"cannot write to {target}: {above} is a file, not a folder")
    if target.exists() or target.is_symlink():
        if not target.is_dir() or target.is_symlink():
            raise OutputError(f"cannot write results to {target}: it is not a folder")
        foreign = sorted(
            p.name for p in target.iterdir() if p.name not in files and not _is_leftover(p.name)
        )
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise OutputError(
                f"{target} holds other files than results ({shown}); name a new "
                "or empty folder, or an earlier result folder"
            )
    return target


def check_writable(target: Path) -> None:
    """Make sure that ``target`` (resolved) can be written, before any work: a file can be
    made in it (if it exists; it is not created here) and its parent takes the new set's
    temporary folder (OutputError naming the folder otherwise)."""
    try:
        if target.is_dir():
            probe = target / f".write-test-{os.getpid()}"
            fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
            os.close(fd)
            probe.unlink()
        aside = target.parent / f".{target.name}.probe-{os.getpid()}"
        aside.mkdir()
        aside.rmdir()
    except OSError as exc:
        raise OutputError(f"cannot write to {target}: {exc.strerror or exc}") from None


@contextlib.contextmanager
def claim(folder: str | Path, files: Sequence[str] = RESULT_FILES) -> Iterator[Path]:
    """Hold the writer's target for the whole command: resolved once, checked (new, empty
    or holding only ``files``), locked (:func:`writer_lock`), checked again under the lock,
    and probed for writing (:func:`check_writable`); yields the resolved folder.  Every
    writer goes through it (``run`` and ``reproduce`` through :class:`ResultFolder`)."""
    target = check_target(folder, files)
    with writer_lock(target):
        check_target(target, files)  # again, now that nobody else can change it
        check_writable(target)
        yield target


def write_whole(path: str | Path, text: str) -> Path:
    """Write the one file ``path`` (a grid file) as a writer of a folder does: the path
    resolved once, the lock held, refused if what stands there is not a regular file (a
    folder, a FIFO), written aside and renamed into place; returns the resolved path."""
    target = resolve_target(path)
    with writer_lock(target):
        if target.exists() and not target.is_file():
            raise OutputError(f"cannot write {target}: it is not a regular file")
        tmp = target.parent / f".{target.name}.{os.getpid()}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise OutputError(
                f"cannot write {target}: {exc.strerror or exc}; it is unchanged"
            ) from None
    return target


@contextlib.contextmanager
def writer_lock(target: Path) -> Iterator[None]:
    """Hold the exclusive lock on ``target`` (``.<name>.lock`` beside the resolved folder)
    or refuse at once.  The lock file is opened without following a link and must be a
    regular file of one link (else refused, its target untouched)."""
    target = resolve_target(target)
    parent = target.parent
    lock = parent / f".{target.name}.lock"
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        parent.mkdir(parents=True, exist_ok=True)
        while True:
            try:
                fd = os.open(lock, flags, 0o666)
            except OSError as exc:
                if exc.errno == errno.ELOOP:  # a symbolic link where the lock goes
                    raise OutputError(
                        f"cannot lock {target}: {lock} is a symbolic link, not a lock file; "
                        "remove it"
                    ) from None
                raise
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode) or info.st_nlink != 1:
                os.close(fd)
                what = "a hard link" if stat.S_ISREG(info.st_mode) else "not a regular file"
                raise OutputError(
                    f"cannot lock {target}: {lock} is not a lock file of coordlearn ({what}); "
                    "remove it"
                )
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
        self.target = check_target(folder)  # resolved: the lock and the swap use this path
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
            mark(self.tmp)  # ours: the next writer may remove it, should we be killed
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
        # only the folders this program made (with its marker): a sibling that merely looks
        # like one (".<out>.old-x") is someone else's and is left alone
        parent, name = self.target.parent, self.target.name
        olds = sorted(p for p in parent.glob(f".{name}.old-*") if ours(p))
        if not self.target.exists() and olds:
            # a writer was killed between its two renames: its old set is the last whole one
            (olds[-1] / MARKER).unlink()
            olds[-1].rename(self.target)
            olds = olds[:-1]
        for stale in [*(p for p in parent.glob(f".{name}.tmp-*") if ours(p)), *olds]:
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
            (self.tmp / MARKER).unlink()  # the new set carries no marker
            if not self.target.exists():
                self.tmp.rename(self.target)
            elif exchange(self.tmp, self.target):
                mark(self.tmp)  # now holds the old set: ours to remove, should we be killed
                shutil.rmtree(self.tmp)
            else:
                old = self.target.parent / f".{self.target.name}.old-{os.getpid()}"
                mark(self.target)  # the old set, ours until it is gone
                self.target.rename(old)
                self.tmp.rename(self.target)
                shutil.rmtree(old)
        except OSError as exc:
            raise OutputError(f"cannot replace {self.target}: {exc.strerror or exc}") from None
        self.committed = True
