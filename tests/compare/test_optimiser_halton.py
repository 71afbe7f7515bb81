"""The stored Halton points the scans read equal scipy's (slides/data/qmc/halton_seed0.csv).

The scans' space-filling samples are ``scipy.stats.qmc.Halton(d, scramble=True,
seed=0)``; the optimiser reads them from a stored copy because importing scipy.stats
costs about a second per diagnosis. If a scipy release changes its scrambling, this test
fails and the file is rewritten with :func:`write` (the scans' points then change with
the library, as they would have without the copy).
"""

from pathlib import Path

import numpy as np
import pytest

from slides.compare import optimiser as opt
from slides.data import halton_table

qmc = pytest.importorskip("scipy.stats").qmc


def write(path: Path) -> None:  # pragma: no cover - run by hand after a scipy change
    import scipy

    lines = [
        "# Scrambled Halton points of scipy.stats.qmc.Halton(d, scramble=True, seed=0).random(4 d),",
        f"# d = 1..12, written by scipy {scipy.__version__}: the scans' space-filling samples "
        "(slides.compare.optimiser),",
        "# read from here because importing scipy.stats costs ~1 s per diagnosis. "
        "tests/compare/test_optimiser_halton.py",
        "# holds them equal to the installed scipy's; one row per point: d, index, its d "
        "coordinates in [0, 1).",
        "d,index,coordinates",
    ]
    for d in range(1, 13):
        for i, row in enumerate(qmc.Halton(d=d, scramble=True, seed=0).random(4 * d)):
            lines.append(",".join([str(d), str(i), *[repr(float(x)) for x in row]]))
    path.write_text("\n".join(lines) + "\n")


def test_stored_points_are_scipys_bit_for_bit():
    table = halton_table()
    assert sorted(table) == list(range(1, 13))
    for d, rows in table.items():
        assert len(rows) == 4 * d
        np.testing.assert_array_equal(
            np.array(rows), qmc.Halton(d=d, scramble=True, seed=0).random(4 * d)
        )


@pytest.mark.parametrize("k, n", [(1, 3), (4, 12), (7, 28), (13, 39), (3, 40)])
def test_unit_halton_stored_or_from_scipy(k, n):
    """Within the table and beyond it (more points, more dimensions) the optimiser's
    samples are scipy's."""
    got = opt._unit_halton(k, n)
    np.testing.assert_array_equal(got, qmc.Halton(d=k, scramble=True, seed=0).random(n))
    assert not got.flags.writeable
