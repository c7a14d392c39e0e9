"""The manifest of a result folder: what it holds, proved on every read.

Every result folder (a sweep's, and ``coordlearn run``'s or ``reproduce``'s) carries
``MANIFEST.csv``: one row per data file (:data:`DATA_FILES`) with its SHA-256 and its rows
(the lines after the header).  It is written in the same atomic step as the files
(:func:`commit`: the new set is built in a sibling folder, the unchanged files hard-linked,
and swapped in by one exchange of the two folders), so that a writer interrupted at any
point leaves the old consistent set or the new one, never a mix; and every reader checks it
first (:func:`verify`), so that a duplicated line, a truncated file or an edited number is
refused with one line naming the file and the command that rebuilds it, instead of being
averaged.

A folder written by an older coordlearn has no manifest: it is refused until it is
certified (``seal``, after its rows pass the store's checks) or written again.

Usage::

    python -m coordlearn.experiment.manifest check DIR [DIR ...]   # verify, change nothing
    python -m coordlearn.experiment.manifest seal DIR [DIR ...]    # certify checked files
    python -m coordlearn.experiment.manifest repair DIR            # drop the damaged files

(``repair`` removes the files that do not match, in one atomic step, and certifies the rest;
then ``coordlearn sweep GRID --out DIR`` runs the cells whose runs went with them.)
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import hashlib
import os
import re
import shutil
import stat
import sys
import uuid
import zlib
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.folder_files import (
    DATA_FILES,
    FOLDER_FILES,
    MANIFEST_FILE,
    STUDY_ONLY_FILES,
    UNCOVERED_FILES,
    repair_command,
)
from coordlearn.experiment.output import MARKER, OutputError, exchange, ours
from coordlearn.experiment.run_rows import check_rows

#: The manifest's columns.
MANIFEST_COLUMNS = ("file", "sha256", "rows")

#: A manifest larger than this is not one (it names a handful of files).
MAX_MANIFEST_BYTES = 64 * 1024
#: A data file larger than this is refused before it is read (a screen of 100,000 runs
#: compresses to a few megabytes).
MAX_DATA_BYTES = 2 * 1024**3

# The marker file of this program's own temporary folders: only those are ever removed
# (output.MARKER, written as each is made).
_MARKER = MARKER
_SWAP = ".swap-"


class ManifestError(SweepError):
    """A folder whose files its manifest does not prove (one line naming the file, the
    problem and the command that rebuilds it)."""


# ------------------------------------------------------------------------------- reading


@contextlib.contextmanager
def _directory(folder: Path) -> Iterator[int]:
    # every file of one check is opened through one descriptor of the folder: a writer that
    # swaps a new set in meanwhile cannot make the manifest of one set meet a file of another
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise ManifestError(f"cannot read {folder}: {exc.strerror or exc}") from None
    try:
        yield fd
    finally:
        os.close(fd)


def _read(dir_fd: int, folder: Path, name: str, limit: int) -> bytes | None:
    """The bytes of ``folder/name`` (None if there is none): a regular file only, at most
    ``limit`` bytes, opened without blocking (a FIFO planted there is refused, not waited
    for)."""
    try:
        info = os.stat(name, dir_fd=dir_fd)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise ManifestError(f"cannot read {folder / name}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ManifestError(f"{folder / name} is not a regular file; remove it")
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK, dir_fd=dir_fd)
    except OSError as exc:
        raise ManifestError(f"cannot read {folder / name}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise ManifestError(f"{folder / name} is not a regular file; remove it")
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise ManifestError(f"{folder / name} is larger than {limit} bytes; not a result file")
    return data


def count_rows(name: str, data: bytes) -> int | None:
    """The rows of a CSV file's bytes (its lines after the header; a last line without its
    newline counts); None when a ``.gz`` file does not decompress."""
    if name.endswith(".gz"):
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error):
            return None
    lines = data.count(b"\n") + (1 if data and not data.endswith(b"\n") else 0)
    return max(lines - 1, 0)


def _parse(folder: Path, text: bytes, rebuild: str) -> dict[str, tuple[str, int]]:
    where = folder / MANIFEST_FILE

    def bad(line: int, problem: str) -> ManifestError:
        return ManifestError(
            f"{where}:{line}: not a manifest ({problem}); rebuild it with {rebuild}"
        )

    try:
        lines = text.decode("ascii").split("\n")
    except UnicodeDecodeError:
        raise bad(1, "not ASCII text") from None
    if lines[-1] != "":
        raise bad(len(lines), "its last line has no end (a truncated file)")
    if lines[0] != ",".join(MANIFEST_COLUMNS):
        raise bad(1, f"its header must be {','.join(MANIFEST_COLUMNS)}")
    out: dict[str, tuple[str, int]] = {}
    for number, line in enumerate(lines[1:-1], start=2):
        parts = line.split(",")
        if len(parts) != 3:
            raise bad(number, f"{len(parts)} fields, not 3")
        name, digest, rows = parts
        if name not in DATA_FILES:
            raise bad(number, f"{name!r} is not a data file of a result folder")
        if name in out:
            raise bad(number, f"{name} is listed twice")
        if not re.fullmatch(r"[0-9a-f]{64}", digest):
            raise bad(number, "a SHA-256 has 64 hex digits")
        if not re.fullmatch(r"[0-9]{1,12}", rows):
            raise bad(number, f"rows must be a whole number, got {rows!r}")
        out[name] = (digest, int(rows))
    return out


def read_manifest(
    folder: str | Path, rebuild: str | None = None
) -> dict[str, tuple[str, int]] | None:
    """``folder``'s manifest: file -> (SHA-256, rows); None if it has none."""
    folder = Path(folder)
    with _directory(folder) as fd:
        return _manifest(fd, folder, rebuild or repair_command(folder))


def _manifest(fd: int, folder: Path, rebuild: str) -> dict[str, tuple[str, int]] | None:
    text = _read(fd, folder, MANIFEST_FILE, MAX_MANIFEST_BYTES)
    return None if text is None else _parse(folder, text, rebuild)


def _short(digest: str) -> str:
    return digest[:12]


def problems(folder: str | Path, rebuild: str | None = None) -> list[tuple[str, str]]:
    """(file, problem) for every data file of ``folder`` that its manifest does not prove:
    a file whose bytes differ, a listed file that is gone, a data file it does not list.
    ManifestError when there is no manifest (and data files) or it is not one."""
    folder = Path(folder)
    rebuild = rebuild or repair_command(folder)
    with _directory(folder) as fd:
        listed = _manifest(fd, folder, rebuild)
        present = {name: _read(fd, folder, name, MAX_DATA_BYTES) for name in DATA_FILES}
    present = {k: v for k, v in present.items() if v is not None}
    if listed is None:
        if present:
            raise ManifestError(
                f"{folder}: no {MANIFEST_FILE} proves what it holds (written by an older "
                f"coordlearn, or damaged); if its files are whole, certify them: python -m "
                f"coordlearn.experiment.manifest seal {folder}"
            )
        return []
    out: list[tuple[str, str]] = []
    for name in DATA_FILES:
        data = present.get(name)
        if name not in listed:
            if data is not None:
                out.append((name, "the manifest does not list it"))
            continue
        digest, rows = listed[name]
        if data is None:
            out.append((name, f"it is gone; the manifest lists {rows} rows"))
            continue
        mine = hashlib.sha256(data).hexdigest()
        if mine != digest:
            now = count_rows(name, data)
            shown = "unreadable" if now is None else f"{now} rows"
            out.append(
                (
                    name,
                    f"{shown}, sha256 {_short(mine)}...; the manifest lists {rows} rows, "
                    f"sha256 {_short(digest)}...",
                )
            )
    return out


def verify(folder: str | Path, rebuild: str | None = None) -> bool:
    """Check every data file of ``folder`` against its manifest: True when they match, False
    when the folder holds no data files (nothing to prove); ManifestError naming the first
    file that does not match and ``rebuild`` (the command that rebuilds it)."""
    folder = Path(folder)
    if not folder.is_dir():
        return False
    rebuild = rebuild or repair_command(folder)
    bad = problems(folder, rebuild)
    if bad:
        name, why = bad[0]
        raise ManifestError(
            f"{folder / name} does not match its manifest ({why}); rebuild it with {rebuild}"
        )
    return (folder / MANIFEST_FILE).exists()


def verified(folder: str | Path) -> Path:
    """``folder`` for a reader, its files checked against its manifest first when it has one
    (:func:`verify`: ManifestError naming a changed file and the command that rebuilds it);
    a folder without a manifest is returned as it is.  Checked at every call (a result
    folder hashes in milliseconds), so an edit between two reads is never missed."""
    folder = Path(folder)
    if (folder / MANIFEST_FILE).exists():
        verify(folder)
    return folder


# ------------------------------------------------------------------------------- writing


def manifest_bytes(entries: Mapping[str, tuple[str, int]]) -> bytes:
    """The text of a manifest of ``entries`` (file -> SHA-256, rows), in :data:`DATA_FILES`
    order."""
    lines = [",".join(MANIFEST_COLUMNS)]
    lines += [f"{n},{entries[n][0]},{entries[n][1]}" for n in DATA_FILES if n in entries]
    return ("\n".join(lines) + "\n").encode("ascii")


def entry(name: str, data: bytes) -> tuple[str, int]:
    """A file's manifest entry (SHA-256, rows) from its bytes."""
    rows = count_rows(name, data)
    return hashlib.sha256(data).hexdigest(), 0 if rows is None else rows


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _write(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, _umask_mode())
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def clean_swaps(folder: Path) -> None:
    """Remove the temporary folders of writers of ``folder`` that were killed (only folders
    that carry this program's marker), and put back the last whole set if a writer was
    killed between the two renames of the fallback swap.  Call it holding the writer lock."""
    real = folder.resolve()
    parent, name = real.parent, real.name
    if not parent.is_dir():
        return
    mine = [p for p in parent.glob(f".{name}{_SWAP}*") if ours(p)]
    olds = sorted(p for p in mine if p.name.endswith(".old"))
    if not real.exists() and olds:
        (olds[-1] / _MARKER).unlink()
        olds[-1].rename(real)
        mine.remove(olds[-1])
    for stale in mine:
        shutil.rmtree(stale, ignore_errors=True)


def check_swappable(folder: Path) -> None:
    """Make sure that :func:`commit` can build a new set beside ``folder`` (its parent must
    take a new folder), before any work; OutputError otherwise."""
    real = folder.resolve()
    probe = real.parent / f".{real.name}{_SWAP}{os.getpid()}-probe"
    try:
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise OutputError(
            f"cannot write to {folder}: its files are replaced by a folder built beside it, "
            f"and {real.parent} takes none ({exc.strerror or exc})"
        ) from None


def commit(
    folder: str | Path, changes: Mapping[str, bytes | None], *, keep_entries: bool = True
) -> list[Path]:
    """Replace the files ``changes`` names in ``folder`` (bytes: the new content; None:
    remove it), keep the others, and write the manifest of the new set, all in one atomic
    step: a reader, or a writer interrupted at any point, sees the old set or the new one.

    The files that do not change keep their manifest entries (they are hard-linked into the
    new set, not read again), so a file damaged before the call stays detectable.  The
    writer must hold the folder's lock (:func:`~coordlearn.experiment.output.writer_lock`).

    Returns the paths written.

    Raises:
        OutputError: the new set cannot be written (no space, permissions); the folder is
            as it was.
    """
    target = Path(folder)
    real = target.resolve()
    unknown = [n for n in changes if n not in DATA_FILES and n not in UNCOVERED_FILES]
    if unknown:
        raise ValueError(f"{unknown[0]} is not a data file of a result folder")
    exists = real.is_dir()
    tmp = real.parent / f".{real.name}{_SWAP}{os.getpid()}-{uuid.uuid4().hex[:8]}"
    written: list[Path] = []
    try:
        old = (read_manifest(real) or {}) if exists and keep_entries else {}
        tmp.mkdir()
        _write(tmp / _MARKER, b"")
        if exists:
            os.chmod(tmp, stat.S_IMODE(os.stat(real).st_mode))
            for item in real.iterdir():
                if item.name in changes or item.name == MANIFEST_FILE:
                    continue
                if item.is_dir() and not item.is_symlink():
                    raise OutputError(
                        f"cannot update {target}: it holds a folder ({item.name}); a result "
                        "folder holds files only"
                    )
                try:
                    os.link(item, tmp / item.name, follow_symlinks=False)
                except OSError:  # a file system without hard links: a copy
                    shutil.copy2(item, tmp / item.name, follow_symlinks=False)
        entries: dict[str, tuple[str, int]] = {}
        for name, data in changes.items():
            if data is not None:
                _write(tmp / name, data)
                if name in DATA_FILES:
                    entries[name] = entry(name, data)
                written.append(target / name)
        for name in DATA_FILES:
            path = tmp / name
            if name in entries or not path.is_file():
                continue
            entries[name] = old[name] if name in old else entry(name, path.read_bytes())
        _write(tmp / MANIFEST_FILE, manifest_bytes(entries))
        written.append(target / MANIFEST_FILE)
        (tmp / _MARKER).unlink()
        _fsync_dir(tmp)
        _swap(tmp, real)
        _fsync_dir(real.parent)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(
            f"cannot write {target}: {exc.strerror or exc}; {target} is unchanged"
        ) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return written


def _swap(tmp: Path, real: Path) -> None:
    if not real.exists():
        tmp.rename(real)
    elif exchange(tmp, real):
        _write(tmp / _MARKER, b"")  # now the old set: ours to remove, should we be killed
        shutil.rmtree(tmp)
    else:  # two renames; clean_swaps() puts the old set back if we die in between
        old = real.parent / f"{tmp.name}.old"
        _write(real / _MARKER, b"")
        real.rename(old)
        tmp.rename(real)
        shutil.rmtree(old)


def _present(folder: Path) -> list[str]:
    """The data files ``folder`` holds (ManifestError if it is no folder or holds none)."""
    if not folder.is_dir():
        raise ManifestError(f"{folder}: no such folder")
    present = [n for n in DATA_FILES if (folder / n).exists() or (folder / n).is_symlink()]
    if not present:
        raise ManifestError(f"{folder}: no data files to certify")
    return present


def write_manifest(folder: str | Path) -> Path:
    """Write ``folder``'s manifest for its data files as they are, without checking their
    rows (:func:`seal` checks them first; a test's hand-made folder without runs has none
    to check)."""
    folder = Path(folder)
    present = _present(folder)
    with _directory(folder) as fd:
        data = {n: _read(fd, folder, n, MAX_DATA_BYTES) for n in present}
    entries = {n: entry(n, b) for n, b in data.items() if b is not None}
    path = folder / MANIFEST_FILE
    tmp = folder / f".{MANIFEST_FILE}.{uuid.uuid4().hex[:8]}.tmp"
    try:
        _write(tmp, manifest_bytes(entries))
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def seal(folder: str | Path) -> Path:
    """Certify ``folder``'s data files as they are: check their rows with the store's own
    readers (one row per run key and run, finite numbers, whole cells, the columns), then
    write its manifest.  For a folder written before manifests (the committed ones), never
    to hide damage: a file whose rows fail is refused and nothing is written."""
    folder = Path(folder)
    _present(folder)
    check_rows(folder)
    return write_manifest(folder)


def repair(folder: str | Path) -> list[str]:
    """Drop the data files of ``folder`` that its manifest does not prove, in one atomic
    step (the rest stay, certified again); returns their names.  A sweep then runs the
    cells whose runs went with them; its tables are written again when it completes."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    whole = True
    try:
        bad = [name for name, _ in problems(folder)]
    except ManifestError:
        if not (folder / MANIFEST_FILE).exists():  # no manifest: certify (seal) or start anew
            raise
        # a manifest that is not one proves nothing
        bad, whole = [n for n in DATA_FILES if (folder / n).exists()], False
    if bad:
        if "code_version.csv" in bad:  # runs whose code is not known are not to be trusted
            bad += ["runs.csv.gz", "degrees.csv.gz"]
        if "runs.csv.gz" in bad:
            bad.append("degrees.csv.gz")  # degrees without their runs: both run again
        bad = [name for name in bad if (folder / name).exists() or name in listed_names(folder)]
        commit(folder, {name: None for name in dict.fromkeys(bad)}, keep_entries=whole)
    return list(dict.fromkeys(bad))


def listed_names(folder: Path) -> set[str]:
    """The files ``folder``'s manifest lists (none if it has no readable manifest)."""
    try:
        return set(read_manifest(folder) or {})
    except ManifestError:
        return set()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m coordlearn.experiment.manifest",
        description="check, certify or repair the manifest of result folders",
    )
    ap.add_argument("action", choices=("check", "seal", "repair"))
    ap.add_argument("folders", nargs="+", metavar="DIR")
    args = ap.parse_args(argv)
    from coordlearn.experiment.output import writer_lock

    try:
        for name in args.folders:
            folder = Path(name)
            if args.action == "check":
                if not verify(folder):
                    raise ManifestError(f"{folder}: no result files to check")
                print(f"{folder}: every file matches its manifest")
            elif args.action == "seal":
                with writer_lock(folder.resolve()):
                    print(f"wrote {seal(folder)}", file=sys.stderr)
            else:
                with writer_lock(folder.resolve()):
                    gone = repair(folder)
                print(
                    f"{folder}: removed {', '.join(gone)}; run its sweep again"
                    if gone
                    else f"{folder}: every file matches its manifest; nothing to repair"
                )
    except (SweepError, OSError) as exc:
        message = str(exc) if isinstance(exc, SweepError) else (exc.strerror or str(exc))
        print(f"coordlearn: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coordlearn: interrupted; every folder is as it was or whole", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = [
    "DATA_FILES",
    "FOLDER_FILES",
    "STUDY_ONLY_FILES",
    "MANIFEST_COLUMNS",
    "MANIFEST_FILE",
    "ManifestError",
    "check_swappable",
    "clean_swaps",
    "commit",
    "count_rows",
    "entry",
    "manifest_bytes",
    "problems",
    "read_manifest",
    "repair",
    "repair_command",
    "seal",
    "UNCOVERED_FILES",
    "verified",
    "verify",
]
