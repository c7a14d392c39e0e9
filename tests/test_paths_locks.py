"""One path and lock discipline for every writer (issue 18, item 1).

Every writer (``run``, ``reproduce``, ``sweep``, ``identify``, ``carry``, ``plausible``)
resolves its target once (``~``, relative parts, symbolic links) and locks the resolved
folder, so a symlink to a folder meets the same lock as the folder itself (two real
processes); the lock file is opened without following links and must be a regular file, so a
link planted where it goes is refused and its target left untouched; stale-folder cleanup
removes only the temporary folders that carry this program's marker; ``sweep`` and
``identify`` refuse ``--out ""`` and a folder of someone else's files, as ``run`` does; an
``--out`` whose parent cannot be written is refused at once.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from coordlearn.experiment import output
from coordlearn.experiment.output import OutputError, writer_lock

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "data" / "sweep" / "example.toml"
SMALL = ["--runs", "2", "--episodes", "300", "--window", "100", "--curve-bin", "50"]

# A real process that holds a folder's lock (output.writer_lock, as every writer does),
# says so, and waits for its stdin to close: the handshake instead of a sleep.
HOLDER = """
import sys
from pathlib import Path
from coordlearn.experiment.output import writer_lock
with writer_lock(Path(sys.argv[1])):
    print("holding", flush=True)
    sys.stdin.read()
"""


def cli(*args: str, module: str = "coordlearn.cli", cwd: Path | None = None):
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def one_line(res: subprocess.CompletedProcess) -> str:
    lines = [ln for ln in res.stderr.strip().splitlines() if ln.strip()]
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith("coordlearn: error: "), res.stderr
    return lines[0]


def writers(out: str) -> dict[str, tuple[list[str], str]]:
    """Each writer's command line on ``out`` (module, arguments)."""
    return {
        "run": (
            ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", out],
            "coordlearn.cli",
        ),
        "reproduce": (
            ["reproduce", "--domains", "HG", "--approaches", "IL", *SMALL, "--out", out],
            "coordlearn.cli",
        ),
        "sweep": (["sweep", str(EXAMPLE), "--out", out], "coordlearn.cli"),
        "identify": (
            ["identify", "--runs", "2", "--episodes", "2001", "--out", out],
            "coordlearn.cli",
        ),
        "carry": ([str(EXAMPLE), "--out", out], "coordlearn.experiment.carry"),
    }


# ------------------------------------------------------------------ one path, one lock


def test_the_target_is_resolved_once(tmp_path, monkeypatch):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HOME", str(tmp_path))
    for typed in ("link", "./link/../real", str(tmp_path / "link"), "~/link", "~/real/"):
        assert output.resolve_target(typed) == real.resolve()
    with pytest.raises(OutputError, match="empty name"):
        output.resolve_target("  ")


@pytest.mark.parametrize("writer", ["run", "reproduce", "sweep", "identify", "carry"])
def test_a_symlink_to_a_held_folder_meets_the_same_lock(tmp_path, writer):
    real = tmp_path / "real"
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(real)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "holding"
        args, module = writers(str(link))[writer]
        line = one_line(cli(*args, module=module))
        assert (
            f"{real.resolve()} is being written by another coordlearn (process {holder.pid})"
            in line
        )
    finally:
        holder.stdin.close()
        holder.wait(timeout=60)
    assert holder.returncode == 0
    assert not list(tmp_path.glob(".real.lock"))  # let go, and no file is left


def test_a_run_through_a_symlink_writes_the_folder_it_names(tmp_path):
    real = tmp_path / "real"
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    res = cli("run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(link))
    assert res.returncode == 0, res.stderr
    assert (
        link.is_symlink() and (real / "summary.csv").is_file() and (real / "MANIFEST.csv").is_file()
    )


# ------------------------------------------------------------------ the lock file itself


@pytest.mark.parametrize("writer", ["run", "sweep", "identify", "carry"])
def test_a_symlink_planted_as_the_lock_is_refused_and_its_target_untouched(tmp_path, writer):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / ".out.lock").symlink_to(victim)
    args, module = writers(str(tmp_path / "out"))[writer]
    line = one_line(cli(*args, module=module))
    assert ".out.lock is a symbolic link" in line
    assert victim.read_text() == "precious\n"
    assert (tmp_path / ".out.lock").is_symlink()  # left as it was, for its owner to remove


def test_a_lock_that_is_no_regular_file_or_a_hard_link_is_refused(tmp_path):
    target = tmp_path / "out"
    os.mkfifo(tmp_path / ".out.lock")
    with pytest.raises(OutputError, match="not a regular file"), writer_lock(target):
        pass
    (tmp_path / ".out.lock").unlink()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    os.link(victim, tmp_path / ".out.lock")
    with pytest.raises(OutputError, match="a hard link"), writer_lock(target):
        pass
    assert victim.read_text() == "precious\n"
    (tmp_path / ".out.lock").unlink()
    with writer_lock(target):  # a plain lock file still works, and goes with the lock
        assert (tmp_path / ".out.lock").is_file()
    assert not (tmp_path / ".out.lock").exists()


# ------------------------------------------------------------------ only our own leftovers


def _planted(parent: Path, name: str) -> Path:
    folder = parent / name
    folder.mkdir()
    (folder / "mine.txt").write_text("not coordlearn's\n")
    return folder


def test_cleanup_leaves_look_alike_siblings_alone(tmp_path):
    old = _planted(tmp_path, ".res.old-x")
    tmp = _planted(tmp_path, ".res.tmp-1")
    swap = _planted(tmp_path, ".res.swap-1-abc")
    # with no target, a look-alike "old set" must not be renamed into its place either
    res = cli("run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(tmp_path / "res"))
    assert res.returncode == 0, res.stderr
    assert not (tmp_path / "res" / "mine.txt").exists()
    res = cli("run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(tmp_path / "res"))
    assert res.returncode == 0, res.stderr
    for folder in (old, tmp, swap):
        assert (folder / "mine.txt").read_text() == "not coordlearn's\n"


def test_cleanup_removes_what_a_killed_writer_left(tmp_path):
    (tmp_path / "res").mkdir()
    left = tmp_path / ".res.tmp-99999999"
    left.mkdir()
    (left / output.MARKER).touch()
    (left / "summary.csv").write_text("half\n")
    with output.ResultFolder(tmp_path / "res") as folder:
        assert not left.exists()
        assert (folder.tmp / output.MARKER).is_file()  # ours, should we be killed now
        folder.write_text("summary.csv", "whole\n")
        folder.commit()
    assert sorted(p.name for p in (tmp_path / "res").iterdir()) == ["summary.csv"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# ------------------------------------------------------------------ run's refusals everywhere


@pytest.mark.parametrize("writer", ["sweep", "identify"])
def test_an_empty_out_is_refused(tmp_path, writer):
    args, module = writers("")[writer]
    line = one_line(cli(*args, module=module, cwd=tmp_path))
    assert "--out must name a folder, got an empty name" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("writer", ["sweep", "identify", "carry"])
def test_a_folder_of_someone_elses_files_is_refused_and_kept(tmp_path, writer):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes\n")
    (out / "summary.csv").write_text("my,own\n1,2\n")
    args, module = writers(str(out))[writer]
    line = one_line(cli(*args, module=module))
    assert "holds other files than results (notes.txt" in line
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.csv"]
    assert (out / "summary.csv").read_text() == "my,own\n1,2\n"


@pytest.mark.parametrize("writer", ["run", "sweep", "identify", "carry"])
def test_an_unwritable_parent_is_refused_at_once(writer):
    args, module = writers("/proc/coordlearn-nowhere/out")[writer]
    line = one_line(cli(*args, module=module))
    assert "cannot write to /proc/coordlearn-nowhere/out" in line


def test_claim_probes_the_folder_and_its_parent(tmp_path, monkeypatch):
    out = tmp_path / "out"
    with output.claim(out) as target:
        assert target == out.resolve() and not out.exists()  # probed, not created
        assert (tmp_path / ".out.lock").is_file()
    real_mkdir = Path.mkdir

    def refuse(self, *a, **k):
        if ".probe-" in self.name:
            raise PermissionError(13, "Permission denied")
        return real_mkdir(self, *a, **k)

    monkeypatch.setattr(Path, "mkdir", refuse)
    with pytest.raises(OutputError, match="cannot write to .*Permission denied"), output.claim(out):
        pass


def test_plausible_writes_through_the_same_lock(tmp_path):
    target = tmp_path / "grid.toml"
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / ".grid.toml.lock").symlink_to(victim)
    with pytest.raises(OutputError, match="symbolic link"):
        output.write_whole(target, "x = 1\n")
    assert victim.read_text() == "precious\n" and not target.exists()
    (tmp_path / ".grid.toml.lock").unlink()
    link = tmp_path / "link.toml"
    link.symlink_to(target)
    assert output.write_whole(link, "x = 1\n") == target.resolve()
    assert target.read_text() == "x = 1\n" and link.is_symlink()
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(OutputError, match="not a regular file"):
        output.write_whole(tmp_path / "dir.toml", "x = 1\n")
