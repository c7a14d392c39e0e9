"""The committed results are what the code computes now.

``data/results/<reading>/`` holds the full-protocol outputs that the book shows (written by
``coordlearn reproduce``, see the README).  These tests recompute a part of them at the same
full protocol (25 runs x 10,000 episodes, master seed 0) and demand the same numbers, so a
change in the code that moves a published number fails CI until the results are reproduced
and committed again.
"""

from __future__ import annotations

import io

import pandas as pd
import pytest

from coordlearn.experiment.protocol import run_experiment
from coordlearn.experiment.reporting import summary_frame
from coordlearn.paper.compare import results_dir

CELLS = {
    "identified": (("HG", "TTG", "TR"), ("IL", "CL1", "CL2", "IDL", "JSAL")),
    "literal": (("TTG",), ("IL", "CL1", "CL2", "IDL", "JSAL")),
}


def _as_committed(frame: pd.DataFrame) -> pd.DataFrame:
    # the committed files carry six significant digits
    buf = io.StringIO()
    frame.to_csv(buf, index=False, float_format="%.6g")
    buf.seek(0)
    return pd.read_csv(buf)


@pytest.mark.parametrize("reading", sorted(CELLS))
def test_committed_summary_rows_are_reproduced(reading):
    domains, approaches = CELLS[reading]
    result = run_experiment(
        list(domains),
        list(approaches),
        runs=25,
        episodes=10_000,
        seed=0,
        reading=reading,
        jobs=2,
        samples=0,
    )
    ours = _as_committed(summary_frame(result)).set_index(["domain", "approach"]).sort_index()
    committed = pd.read_csv(results_dir(reading) / "summary.csv").set_index(["domain", "approach"])
    committed = committed.loc[ours.index]
    pd.testing.assert_frame_equal(ours, committed, check_exact=False, rtol=1e-9)


@pytest.mark.parametrize(
    ("reading", "sweep_name"), [("identified", "plausible-cells"), ("literal", "tables-literal")]
)
def test_the_sweeps_base_reading_is_the_committed_table(reading, sweep_name):
    # Two commands, one set of numbers: `coordlearn sweep` (the rebuilt plausible set, which
    # holds the identified reading, and the literal one-at-a-time tables, its base reading)
    # and `coordlearn reproduce` (data/results) ran the same 45 cells with the same seed.
    # The sweep's summary is computed from its stored runs, which carry six
    # significant digits, so the two agree to that rounding, not to the last digit.
    import numpy as np

    from coordlearn.experiment.readings import get_reading
    from coordlearn.experiment.run_keys import reading_id
    from coordlearn.paths import data_dir

    sweep = pd.read_csv(data_dir() / "sweep" / sweep_name / "summary.csv")
    ours = sweep[sweep["reading_id"] == reading_id(get_reading(reading))]
    ours = ours.drop_duplicates(["domain", "approach"])  # (a reading may be listed twice)
    ours = ours.drop(columns=["reading_id", "run_key"]).set_index(["domain", "approach"])
    ours = ours.sort_index()
    committed = pd.read_csv(results_dir(reading) / "summary.csv")
    committed = committed.set_index(["domain", "approach"]).sort_index()
    assert ours.index.equals(committed.index) and len(ours) == 45
    assert list(ours.columns) == list(committed.columns)
    assert np.allclose(ours.to_numpy(), committed.to_numpy(), rtol=3e-5, atol=5e-5, equal_nan=True)
