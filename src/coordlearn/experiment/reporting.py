"""Tidy CSV outputs of an experiment, written as one whole set, and the paper's reported tables.

Files (one row per observation, the paper's column names where it has them):

* ``summary.csv``: one row per (domain, approach), the columns of Tables II/III;
* ``runs.csv``: one row per run, the per-run measures and counts;
* ``curves.csv``: learning curves (Fig. 5), mean over runs per bin of episodes;
* ``independent_degrees.csv``: final xi per robot and cell, mean over runs (Fig. 7; for CL,
  1 - the fraction of runs in which the cell was coordinated);
* ``trajectories.csv``: the sampled episodes' cells per time step (Fig. 6);
* ``transitions.csv``: the same episodes as counts of one-step moves (from cell, to cell) per
  robot, summed over runs: what Fig. 6 draws, small enough to keep beside the tables.
"""

from __future__ import annotations

import gzip
import io
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from coordlearn.env.domains import load_domain
from coordlearn.experiment.manifest import MANIFEST_FILE, entry, manifest_bytes
from coordlearn.experiment.output import RESULT_FILES, OutputError, ResultFolder
from coordlearn.experiment.protocol import SUMMARY_COLUMNS, ExperimentResult
from coordlearn.experiment.run_rows import run_row
from coordlearn.paths import paper_tables_csv

#: The files of a result folder (:mod:`coordlearn.experiment.output` writes them as one set).
OUTPUT_FILES = RESULT_FILES


def check_writable(folder: str | Path) -> Path:
    """Create ``folder`` if needed and make sure a file can be written there."""
    out = Path(folder)
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise OutputError(
            f"cannot write to the output folder {out}: {exc.strerror or exc}"
        ) from None
    return out


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def csv_text(frame: pd.DataFrame) -> str:
    """A frame as the project's CSV text (6 significant digits)."""
    return frame.to_csv(index=False, float_format="%.6g")


def write_csv_atomic(frame: pd.DataFrame, path: str | Path) -> None:
    """Write to a temporary file beside ``path`` and rename it into place, so that an
    interrupted run never leaves a half-written result file.

    A path ending in ``.gz`` is written gzip-compressed with a fixed header (no file name,
    time 0), so that the same rows always give the same bytes."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _umask_mode())  # mkstemp makes 0600; a result file is as the umask says
        with os.fdopen(fd, "wb") as fh:
            fh.write(csv_bytes(frame, path.name))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def csv_bytes(frame: pd.DataFrame, name: str) -> bytes:
    """The bytes of the file ``name`` holding ``frame``: :func:`csv_text`, gzip-compressed
    with a fixed header (no file name, time 0) when the name ends in ``.gz``, so that the
    same rows always give the same bytes."""
    data = csv_text(frame).encode("utf-8")
    if not name.endswith(".gz"):
        return data
    buffer = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, mtime=0) as gz:
        gz.write(data)
    return buffer.getvalue()


def summary_frame(result: ExperimentResult) -> pd.DataFrame:
    return pd.DataFrame(result.summary, columns=list(SUMMARY_COLUMNS))


def runs_frame(result: ExperimentResult) -> pd.DataFrame:
    return pd.DataFrame([run_row(r) for r in result.runs])


def curves_frame(result: ExperimentResult) -> pd.DataFrame:
    cells: dict[tuple[str, str], list] = {}
    for r in result.runs:
        cells.setdefault((r.domain, r.approach), []).append(r)
    frames = []
    for (d, a), rs in cells.items():
        reward = np.mean([r.curve_reward for r in rs], axis=0)
        coll = np.mean([r.curve_collision for r in rs], axis=0)
        episode = np.arange(1, len(reward) + 1) * result.curve_bin
        frames.append(
            pd.DataFrame(
                {
                    "domain": d,
                    "approach": a,
                    "episode": episode,
                    "reward": reward,
                    "collision_fraction": coll,
                }
            )
        )
    return (
        pd.concat(frames, ignore_index=True)
        if frames
        else pd.DataFrame(columns=["domain", "approach", "episode", "reward", "collision_fraction"])
    )


def independent_degrees_frame(result: ExperimentResult) -> pd.DataFrame:
    cells: dict[tuple[str, str], list] = {}
    for r in result.runs:
        if r.independent_degree is not None:
            cells.setdefault((r.domain, r.approach), []).append(r.independent_degree)
    frames = []
    for (d, a), xs in cells.items():
        xi = np.mean(xs, axis=0)
        dom = load_domain(d)
        for robot in range(2):
            frames.append(
                pd.DataFrame(
                    {
                        "domain": d,
                        "approach": a,
                        "robot": robot + 1,
                        "cell": np.arange(dom.n_cells),
                        "row": dom.coords[:, 0],
                        "col": dom.coords[:, 1],
                        "independent_degree": xi[robot],
                    }
                )
            )
    cols = ["domain", "approach", "robot", "cell", "row", "col", "independent_degree"]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=cols)


def trajectories_frame(result: ExperimentResult, domains: set[str] | None = None) -> pd.DataFrame:
    """Long table of the sampled episodes: one row per (run, episode, t) with both cells
    (-1 once a robot has left the grid); only for ``domains`` if given."""
    frames = []
    for r in result.runs:
        if domains is not None and r.domain not in domains:
            continue
        traj = r.trajectories
        for k, ep in enumerate(r.sampled):
            on = (traj[k] >= 0).any(axis=1)
            t = np.flatnonzero(on)
            frames.append(
                pd.DataFrame(
                    {
                        "domain": r.domain,
                        "approach": r.approach,
                        "run": r.run,
                        "episode": int(ep) + 1,
                        "t": t,
                        "robot1_cell": traj[k, t, 0],
                        "robot2_cell": traj[k, t, 1],
                    }
                )
            )
    cols = ["domain", "approach", "run", "episode", "t", "robot1_cell", "robot2_cell"]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=cols)


def transitions_frame(trajectories: pd.DataFrame) -> pd.DataFrame:
    """What Fig. 6 draws, from a :func:`trajectories_frame`, summed over runs and episodes.

    Rows with ``robot`` 1 or 2 count that robot's one-step moves ``from_cell`` -> ``to_cell``
    (a bump counts as from = to); rows with ``robot`` 0 count the episodes that ended with
    both robots on one cell (a collision there, ``from_cell`` = ``to_cell``).  ``episodes``
    is the number of sampled episodes of the (domain, approach).
    """
    keys = ["domain", "approach", "run", "episode"]
    cols = ["domain", "approach", "robot", "from_cell", "to_cell"]
    if trajectories.empty:
        return pd.DataFrame(columns=cols + ["count", "episodes"])
    following = trajectories.groupby(keys, sort=False)[["robot1_cell", "robot2_cell"]].shift(-1)
    parts = []
    for robot in (1, 2):
        frm, to = trajectories[f"robot{robot}_cell"], following[f"robot{robot}_cell"]
        ok = (frm >= 0) & (to >= 0)
        parts.append(
            pd.DataFrame(
                {
                    "domain": trajectories["domain"][ok],
                    "approach": trajectories["approach"][ok],
                    "robot": robot,
                    "from_cell": frm[ok].astype(int),
                    "to_cell": to[ok].astype(int),
                }
            )
        )
    last = trajectories.groupby(keys, sort=False).tail(1)
    hit = last[(last["robot1_cell"] == last["robot2_cell"]) & (last["robot1_cell"] >= 0)]
    parts.append(
        pd.DataFrame(
            {
                "domain": hit["domain"],
                "approach": hit["approach"],
                "robot": 0,
                "from_cell": hit["robot1_cell"],
                "to_cell": hit["robot1_cell"],
            }
        )
    )
    counts = pd.concat(parts).groupby(cols, sort=True).size().reset_index(name="count")
    episodes = (
        trajectories.groupby(["domain", "approach"])[["run", "episode"]]
        .apply(lambda g: len(g.drop_duplicates()))
        .rename("episodes")
        .reset_index()
    )
    return counts.merge(episodes, on=["domain", "approach"], how="left")


def write_results(
    result: ExperimentResult,
    folder: str | Path | ResultFolder,
    trajectory_domains: set[str] | None = None,
) -> list[Path]:
    """Write the files of :data:`OUTPUT_FILES` as one set and put it in place of ``folder``
    (a :class:`~coordlearn.experiment.output.ResultFolder` already held, or a path, for
    which one is taken here); returns the files' final paths."""
    if not isinstance(folder, ResultFolder):
        with ResultFolder(folder) as held:
            return write_results(result, held, trajectory_domains)
    trajectories = trajectories_frame(result, trajectory_domains)
    frames = {
        "summary.csv": summary_frame(result),
        "runs.csv": runs_frame(result),
        "curves.csv": curves_frame(result),
        "independent_degrees.csv": independent_degrees_frame(result),
        "trajectories.csv": trajectories,
        "transitions.csv": transitions_frame(trajectories),
    }
    paths = [write_file(folder, name, csv_text(frame)) for name, frame in frames.items()]
    # the manifest of the set, swapped in with it
    entries = {name: entry(name, folder.path(name).read_bytes()) for name in frames}
    paths.append(write_file(folder, MANIFEST_FILE, manifest_bytes(entries).decode("ascii")))
    folder.commit()
    return paths


def write_file(folder: ResultFolder, name: str, text: str) -> Path:
    """One file of a result set (a separate function so that fault-injection tests can slow
    or break the write phase)."""
    return folder.write_text(name, text)


def paper_tables() -> pd.DataFrame:
    """Tables II and III as transcribed in ``coordlearn/data/paper/reported_tables.csv``."""
    return pd.read_csv(paper_tables_csv())
