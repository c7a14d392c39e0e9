"""Fault injection on the command line: bad input, interruptions, a full disk and a second
writer can never corrupt, mix or silently inflate a result folder.

Each case was reproduced on the command line before the fix (the project's issue on
hardening): repeated names counted the same runs twice, a kill during the write phase left a
mix of new and old files, two writers mixed their files, Ctrl-C with two jobs waited for all
queued runs, huge sizes ended in tracebacks, ``--out /`` wrote into ``/``.  The map files'
cases are in ``tests/test_faults_maps.py``.
"""

from __future__ import annotations

import contextlib
import errno
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coordlearn import cli
from coordlearn.experiment import output, reporting
from coordlearn.experiment.output import RESULT_FILES, writer_lock

SMALL = ["--runs", "2", "--episodes", "300", "--window", "100", "--curve-bin", "50"]


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "coordlearn.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_error_line(err: str, alone: bool = True) -> str:
    """The one error line of stderr; ``alone``: nothing else was printed (an error found
    before any work started), else the progress of the work before it may precede it."""
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("coordlearn: error: ")]
    assert len(errors) == 1, err
    if alone:
        assert lines == errors, err
    else:
        assert lines[-1] == errors[0], err
    return errors[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def earlier(tmp_path) -> Path:
    """A result folder written by an earlier command (HG IL, seed 1)."""
    out = tmp_path / "res"
    assert (
        cli.main(
            ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--seed", "1", "--out", str(out)]
        )
        == 0
    )
    return out


# ------------------------------------------------------------------ 1. repeated names


def test_repeated_names_run_once(tmp_path, capsys):
    out = tmp_path / "x"
    code = cli.main(
        [
            "reproduce",
            "--domains",
            "HG",
            "hg",
            "--approaches",
            "IL",
            "il",
            *SMALL,
            "--out",
            str(out),
        ]
    )
    assert code == 0
    err = capsys.readouterr().err
    assert "domain HG given more than once" in err and "approach IL given more than once" in err
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 2  # 2 runs of one cell, not 8
    single = tmp_path / "single"
    assert (
        cli.main(["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(single)]) == 0
    )
    assert (out / "summary.csv").read_bytes() == (single / "summary.csv").read_bytes()
    assert (
        cli.main(
            ["run", "--domain", "HG,hg", "--approach", "IL", *SMALL, "--out", str(tmp_path / "y")]
        )
        == 0
    )
    assert len(pd.read_csv(tmp_path / "y" / "runs.csv")) == 2


def test_the_protocol_refuses_a_cell_twice():
    from coordlearn.experiment.protocol import run_experiment
    from coordlearn.params import Parameters

    with pytest.raises(ValueError, match="domain HG given more than once"):
        run_experiment(
            ["HG", "hg"], "IL", runs=2, episodes=300, params=Parameters(averaged_episodes=100)
        )


# ------------------------------------------------------------------ 2. the write phase

SLOW_WRITE = """
import sys, time
from coordlearn import cli
from coordlearn.experiment import reporting
real = reporting.write_file
def slow(folder, name, text):
    path = real(folder, name, text)
    print("wrote-one", flush=True)
    time.sleep(60)
    return path
reporting.write_file = slow
sys.exit(cli.main(sys.argv[1:]))
"""


def test_a_kill_in_the_write_phase_leaves_the_earlier_set(earlier):
    before = snapshot(earlier)
    args = [
        "run",
        "--domain",
        "HG",
        "--approach",
        "IL",
        *SMALL,
        "--seed",
        "2",
        "--out",
        str(earlier),
    ]
    child = subprocess.Popen(
        [sys.executable, "-c", SLOW_WRITE, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert child.stdout.readline().strip() == "wrote-one"  # one new file is written aside
    child.kill()
    child.wait()
    assert snapshot(earlier) == before  # the old set, whole
    stale = list(earlier.parent.glob(".res.tmp-*"))
    assert stale  # what the killed writer left behind ...
    assert cli.main(args) == 0  # ... is cleaned by the next writer, which replaces the set
    assert not list(earlier.parent.glob(".res.tmp-*"))
    assert snapshot(earlier) != before and sorted(snapshot(earlier)) == sorted(before)


def test_ctrl_c_in_the_write_phase_leaves_the_earlier_set(earlier, monkeypatch, capsys):
    before = snapshot(earlier)
    calls = []

    def interrupted(folder, name, text):
        calls.append(name)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return folder.write_text(name, text)

    monkeypatch.setattr(reporting, "write_file", interrupted)
    code = cli.main(
        ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--seed", "2", "--out", str(earlier)]
    )
    assert code == 130
    assert capsys.readouterr().err.strip().endswith(f"interrupted; {earlier} is as it was")
    assert snapshot(earlier) == before
    assert not list(earlier.parent.glob(".res.tmp-*"))


def test_a_full_disk_names_the_file_and_changes_nothing(earlier, monkeypatch, capsys):
    before = snapshot(earlier)
    real, calls = os.fsync, []

    def full(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(output.os, "fsync", full)
    code = cli.main(
        ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--seed", "2", "--out", str(earlier)]
    )
    assert code == 2
    line = one_error_line(capsys.readouterr().err, alone=False)
    assert f"cannot write {earlier / 'runs.csv'}: No space left on device" in line
    assert f"{earlier} is unchanged" in line
    assert snapshot(earlier) == before and not list(earlier.parent.glob(".res.tmp-*"))


def test_a_really_full_file_system(tmp_path):
    """A tmpfs of half the size the results need (needs root and permission to mount;
    skipped otherwise)."""
    args = ("run", "--domain", "HG", "--approach", "IL", *SMALL)
    assert run_cli(*args, "--out", str(tmp_path / "whole")).returncode == 0
    need = sum(f.stat().st_size for f in (tmp_path / "whole").iterdir())
    size = max(4096, need // 2 // 4096 * 4096)  # whole pages, at most half of what is needed
    assert size < need
    mnt = tmp_path / "small"
    mnt.mkdir()
    if (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("cannot mount a small tmpfs here")
    try:
        res = run_cli(*args, "--out", str(mnt / "res"))
        assert res.returncode == 2
        assert "No space left on device" in one_error_line(res.stderr, alone=False)
        assert not (mnt / "res").exists() and not list(mnt.glob(".res.tmp-*"))
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_result_files_get_the_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert (
            cli.main(
                ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(tmp_path / "m")]
            )
            == 0
        )
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in (tmp_path / "m").iterdir()}
    assert set(modes) == set(RESULT_FILES) and set(modes.values()) == {0o644}


# ------------------------------------------------------------------ 3. two writers


def test_a_second_writer_is_refused(earlier, capsys):
    before = snapshot(earlier)
    with writer_lock(earlier):
        code = cli.main(
            ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(earlier)]
        )
    assert code == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{earlier} is being written by another coordlearn (process {os.getpid()})" in line
    assert snapshot(earlier) == before
    assert not (earlier.parent / ".res.lock").exists()  # the lock leaves no file behind


def test_two_commands_at_once(tmp_path):
    out = tmp_path / "both"
    args = ["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(out)]
    first = subprocess.Popen(
        [sys.executable, "-c", SLOW_WRITE, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert first.stdout.readline().strip() == "wrote-one"  # holds the lock, writing
        second = run_cli(*args)
        assert second.returncode == 2
        assert "is being written by another coordlearn" in one_error_line(second.stderr)
    finally:
        first.kill()
        first.wait()
    assert not out.exists()


# ------------------------------------------------------------------ 4. Ctrl-C


# A command line that says when it is ready to be interrupted: the parent once Python's
# Ctrl-C handler is in place, each worker process once it starts a run (the compiled loop
# follows at once, the compile cache being warm).  A worker then repeats its run without
# end, so that the command is always busy in the compiled loops when Ctrl-C comes: no run
# of a real domain is reliably long (literal HG IL, once hours, now learns in seconds), and
# a run of billions of episodes would need gigabytes for its curves.
READY_RUN = """
import os, signal, sys
from coordlearn import cli
from coordlearn.experiment import executors
real = executors.execute
def announced(task):
    # one write of a whole line (atomic on a pipe): with print, two workers starting at once
    # once wrote "worker-runningworker-running" and the handshake missed a worker
    os.write(1, b"worker-running\\n")
    while True:
        real(task)
executors.execute = announced
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
print("handler-installed", flush=True)
sys.exit(cli.main(sys.argv[1:]))
"""
#: How long the handshake may take (a cold compile cache, a loaded machine).
HANDSHAKE_LIMIT = 300.0
#: How long Ctrl-C may take to stop the command.  The README promises about a second; on
#: a loaded machine (two CPU-heavy jobs on two cores) the parent may wait for a core, so the
#: limit is generous.  It still separates stopping at once from waiting for the runs: each
#: of them would take more than ten minutes.
CTRL_C_LIMIT = 15.0


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_returns_within_a_second(tmp_path, jobs):
    out = tmp_path / "slow"
    # each worker repeats its run until it is stopped (READY_RUN)
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            READY_RUN,
            "run",
            "--domain",
            "HG",
            "--approach",
            "IL",
            "--reading",
            "literal",
            "--runs",
            "2",
            "--episodes",
            "200000",
            "--jobs",
            jobs,
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a shell starts background jobs with Ctrl-C ignored, and a
        # process that inherits that keeps ignoring it (so would this child, if pytest ran
        # in the background)
        preexec_fn=_default_interrupts,
        # its own process group, so that a failing test can stop the workers too (a worker of
        # this child repeats its run forever, and once outlived a failed test by 20 minutes)
        start_new_session=True,
    )
    try:
        # the handshake instead of a sleep: wait until the handler is installed and every
        # worker (one per run, at most --jobs) has started its run
        lines = _read_until(child, "worker-running", min(int(jobs), 2))
        assert lines[0] == "handler-installed", lines
        start = time.monotonic()
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=120)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, signal.SIGKILL)  # the child and any worker left behind
        child.wait()
    elapsed = time.monotonic() - start
    assert child.returncode == 130, err
    assert elapsed < CTRL_C_LIMIT, f"took {elapsed:.1f} s to stop"
    assert err.strip().splitlines()[-1] == f"coordlearn: interrupted; {out} is as it was"
    assert not out.exists()


def _read_until(child: subprocess.Popen[str], line: str, count: int) -> list[str]:
    """The child's stdout lines until ``line`` has come ``count`` times (a bounded wait).

    A thread reads, so that a child that never says ``line`` fails the test instead of
    hanging it; it stops reading once the handshake is complete.
    """
    got: queue.Queue[str | None] = queue.Queue()
    enough = threading.Event()

    def read() -> None:
        assert child.stdout is not None
        while not enough.is_set():
            text = child.stdout.readline()
            got.put(text or None)
            if not text:
                return

    threading.Thread(target=read, daemon=True).start()
    deadline = time.monotonic() + HANDSHAKE_LIMIT
    lines: list[str] = []
    while sum(seen.count(line) for seen in lines) < count:
        try:
            text = got.get(timeout=max(deadline - time.monotonic(), 0.01))
        except queue.Empty:
            raise AssertionError(
                f"no handshake after {HANDSHAKE_LIMIT:.0f} s; read {lines}"
            ) from None
        assert text is not None, f"the command ended before its runs started; read {lines}"
        lines.append(text.strip())
        if sum(seen.count(line) for seen in lines) >= count:
            enough.set()
    return lines


def _default_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


# The same handshake for a sweep on a local Dask cluster: the parent says when its handler is
# in place, each Dask worker when it starts a unit of runs (the function is pickled by value,
# so the workers run this one), and then repeats it without end.  -c, so that the workers'
# spawned processes do not run this script again as their main module.
READY_DASK = """
import os, signal, sys
from coordlearn import cli
from coordlearn.experiment import executors
real = executors.execute_checked
def announced(unit, version):
    os.write(1, b"worker-running\\n")
    while True:
        real(unit, version)
executors.execute_checked = announced
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
print("handler-installed", flush=True)
sys.exit(cli.main(sys.argv[1:]))
"""

DASK_GRID = """
domains = ["HG"]
approaches = ["IL"]
runs = 4
episodes = 300
window = 100
seed = 7
[factors]
step_cap = [250, 1000]
"""


@pytest.mark.parametrize("to", ["parent", "group"])
@pytest.mark.parametrize("where", ["dask", "pool"])
def test_ctrl_c_of_a_sweep_is_quick_and_quiet(tmp_path, to, where):
    # on a local Dask cluster, and on the fork pool that `run` uses too (one executor)
    if where == "dask":
        pytest.importorskip("distributed")
        script, flags = READY_DASK, ["--dask", "local"]
    else:
        script, flags = READY_RUN, []
    grid = tmp_path / "grid.toml"
    grid.write_text(DASK_GRID)
    out = tmp_path / "swept"
    child = subprocess.Popen(
        [sys.executable, "-c", script, "sweep", str(grid), "--out", str(out), "--jobs", "2"]
        + flags,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_interrupts,
        start_new_session=True,
    )
    try:
        lines = _read_until(child, "worker-running", 2)
        assert lines[0] == "handler-installed", lines
        start = time.monotonic()
        if to == "group":  # as a terminal's Ctrl-C: to the command and its workers
            os.killpg(child.pid, signal.SIGINT)
        else:
            child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=120)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, signal.SIGKILL)
        child.wait()
    elapsed = time.monotonic() - start
    assert child.returncode == 130, err
    assert elapsed < CTRL_C_LIMIT, f"took {elapsed:.1f} s to stop"
    # no worker tracebacks and none of Dask's warnings while it closes (the nannies waited
    # 4 s per busy worker, saying so, before they killed it)
    assert "Traceback" not in err and " - WARNING - " not in err and " - ERROR - " not in err, err
    assert err.strip().splitlines()[-1].startswith("coordlearn: interrupted; the finished cells")


# ------------------------------------------------------------------ 5. sizes


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--episodes", "1000000000"),
        ("--episodes", str(10**12)),
        ("--episodes", str(10**30)),
        ("--runs", "1000000000"),
    ],
)
def test_sizes_beyond_the_machine_are_refused_with_the_estimate(tmp_path, flag, value):
    # refused before any work: such a run would never end, and run_cli's timeout (a
    # generous cap, not a speed test) would fail the test; nothing else may be printed
    res = run_cli(
        "run", "--domain", "HG", "--approach", "IL", flag, value, "--out", str(tmp_path / "big")
    )
    assert res.returncode == 2
    line = one_error_line(res.stderr)
    assert "need about" in line and "GiB available" in line
    assert not (tmp_path / "big").exists()


def test_jobs_are_capped_at_the_runs(tmp_path):
    def timed(jobs: str, name: str) -> tuple[subprocess.CompletedProcess, float]:
        start = time.monotonic()
        res = run_cli(
            "run",
            "--domain",
            "HG",
            "--approach",
            "IL",
            *SMALL,
            "--jobs",
            jobs,
            "--out",
            str(tmp_path / name),
        )
        return res, time.monotonic() - start

    baseline, usual = timed("2", "two")  # the same runs with as many jobs as runs
    res, took = timed("300", "j")
    assert baseline.returncode == 0 and res.returncode == 0, res.stderr
    assert "note: --jobs 300: running 2 worker process(es) for 2 run(s)" in res.stderr
    # 300 worker processes would take far longer than the two it needs; the limit scales
    # with the measured baseline, so a loaded machine slows both alike
    assert took < 3 * usual + 10, (took, usual)
    assert (tmp_path / "j" / "summary.csv").read_bytes() == (
        tmp_path / "two" / "summary.csv"
    ).read_bytes()


# ------------------------------------------------------------------ 6. the output folder


@pytest.mark.parametrize("target", ["", "/", "~"])
def test_folders_with_other_files_are_never_written(target, capsys):
    code = cli.main(["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", target])
    assert code == 2
    line = one_error_line(capsys.readouterr().err)
    assert "empty name" in line or "holds other files than results" in line


def test_a_folder_of_someone_elses_files_is_kept(tmp_path, capsys):
    mine = tmp_path / "notes"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    assert cli.main(["run", "--domain", "HG", "--approach", "IL", *SMALL, "--out", str(mine)]) == 2
    assert "holds other files than results (thesis.tex)" in capsys.readouterr().err
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]


# ------------------------------------------------------------------ 7. smaller cases


def test_each_bad_number_names_its_flag(capsys):
    for flag, value in (
        ("--seed", "-1"),
        ("--runs", "1"),
        ("--jobs", "0"),
        ("--window", "0"),
        ("--alpha", "0"),
        ("--curve-bin", "7"),
    ):
        code = cli.main(["run", "--domain", "HG", "--approach", "IL", flag, value, "--out", "x"])
        assert code == 2
        assert flag in one_error_line(capsys.readouterr().err), flag


def test_readings_are_case_insensitive(tmp_path):
    assert (
        cli.main(
            [
                "run",
                "--domain",
                "HG",
                "--approach",
                "IL",
                *SMALL,
                "--reading",
                "LITERAL",
                "--out",
                str(tmp_path / "r"),
            ]
        )
        == 0
    )
    assert cli.main(["show", "hg", "--reading", " Identified"]) == 0


def test_identify_checks_before_any_progress():
    res = run_cli("identify", "--jobs", "0", "--out", "unused")
    assert res.returncode == 2
    assert one_error_line(res.stderr) == "coordlearn: error: --jobs must be at least 1, got 0"


def test_show_shows_every_domain_named(capsys):
    assert cli.main(["show", "HG,TR"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("HG:") and "\n\nTR:" in out


def test_an_option_without_values_is_refused(capsys):
    assert cli.main(["reproduce", "--domains", "--out", "x"]) == 2
    assert "--domains" in one_error_line(capsys.readouterr().err)


def test_show_interrupted_says_only_that(monkeypatch, capsys):
    from coordlearn.env import domains

    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(domains.Domain, "describe", interrupted)
    assert cli.main(["show", "HG"]) == 130
    assert capsys.readouterr().err.strip() == "coordlearn: interrupted"


# ------------------------------------------------------------------ 8. any numbers

NUMBERS = st.integers(min_value=-(10**40), max_value=10**40)


@settings(max_examples=300, deadline=None)
@given(
    runs=NUMBERS,
    episodes=NUMBERS,
    jobs=NUMBERS,
    seed=NUMBERS,
    window=NUMBERS,
    curve_bin=NUMBERS,
    alpha=st.floats(allow_nan=True, allow_infinity=True),
)
def test_any_protocol_numbers_pass_or_name_their_flag(
    runs, episodes, jobs, seed, window, curve_bin, alpha
):
    import argparse

    args = argparse.Namespace(
        runs=runs,
        episodes=episodes,
        jobs=jobs,
        seed=seed,
        window=window,
        curve_bin=curve_bin,
        alpha=alpha,
    )
    valid = (
        runs >= 2
        and episodes >= 2
        and jobs >= 1
        and seed >= 0
        and 1 <= window < episodes
        and curve_bin >= 1
        and episodes % curve_bin == 0
        and 0.0 < alpha <= 1.0
    )
    try:
        cli.check_counts(args)
    except cli.UsageError as exc:
        assert not valid
        message = str(exc)
        assert "\n" not in message and message.startswith("--")
    else:
        assert valid
