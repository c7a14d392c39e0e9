"""Folders that tests build by hand as a sweep's files (a summary and readings, sometimes
degrees, no runs): their manifest, written as a sweep writes it, so that the readers, which
verify every folder first, read them.  ``manifest.seal`` would refuse them (it checks that
every cell has its runs, which these folders leave out on purpose)."""

from __future__ import annotations

from pathlib import Path

from coordlearn.experiment.manifest import DATA_FILES, MANIFEST_FILE, entry, manifest_bytes


def certify(folder: Path) -> None:
    """Write ``folder``'s MANIFEST.csv for the data files it holds."""
    entries = {
        name: entry(name, (folder / name).read_bytes())
        for name in DATA_FILES
        if (folder / name).is_file()
    }
    (folder / MANIFEST_FILE).write_bytes(manifest_bytes(entries))
