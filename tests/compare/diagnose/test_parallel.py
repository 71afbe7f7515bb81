"""A round's units fitted in worker processes give what one process gives, in the same order.

The data are the synthetic sets of tests/compare/synthetic.py (numpy only, written apart
from the library) with the encoder delays hidden; the units are every library effect on
z that the data can tell (the round's candidates), scanned; two of them fitted in full.
"""

from __future__ import annotations

import numpy as np
import pytest

from slides.compare import dataset as dset
from slides.compare import residuals as rsd
from slides.compare.diagnose import FitContext, FittedModel, fit_unit, scan_unit
from slides.compare.diagnose import parallel as par
from slides.compare.diagnose import units as un
from slides.compare.model_spec import ModelSpec
from slides.errors import ValidationError


@pytest.fixture(scope="module")
def round_inputs(machine, dataset):
    _, ms = dataset("delay", kinds=("speed", "slide"))
    data = dset.build_dataset(ms, machine).thinned(80)
    spec = ModelSpec.from_machine(machine)
    ev = rsd.Objective(spec, (), data, dset.Options()).evaluate(())
    model = FittedModel(spec, (), np.zeros(0), ev)
    units, _ = un.candidate_units(spec, data)
    return model, FitContext(machine, data, dset.Options()), units


def _same(a, b):
    assert a.effect is b.effect and a.axis == b.axis
    assert [p.key for p in a.fit.free] == [p.key for p in b.fit.free]
    np.testing.assert_array_equal(a.fit.values, b.fit.values)
    assert a.bic == b.bic
    assert a.fit.evaluation.chi2 == b.fit.evaluation.chi2


def test_scans_in_two_workers_equal_one_process_in_order(round_inputs):
    model, context, units = round_inputs
    assert len(units) >= 3
    jobs = [(u, model, context) for u in units]
    done = []
    one = par.map_trials(scan_unit, jobs, units, workers=1)
    two = par.map_trials(scan_unit, jobs, units, workers=2, done=done.append)
    assert sorted(done) == list(range(len(units)))
    for a, b, u in zip(one, two, units, strict=True):
        assert b.effect is u.effect  # the effect is put back from the unit
        _same(a, b)
    assert par._JOBS == {}  # nothing kept after the map


def _fit(unit, model, context):
    return fit_unit(unit, model, context)


def test_full_fits_in_workers_equal_one_process(round_inputs):
    model, context, units = round_inputs
    pick = [u for u in units if u.effect.slot in ("sensors", "friction")]
    jobs = [(u, model, context) for u in pick]
    for a, b in zip(
        par.map_trials(_fit, jobs, pick, workers=1),
        par.map_trials(_fit, jobs, pick, workers=3),
        strict=True,
    ):
        _same(a, b)


def test_worker_count(monkeypatch):
    monkeypatch.delenv("SLIDES_WORKERS", raising=False)
    assert 1 <= par.worker_count() <= par.MAX_WORKERS
    assert par.worker_count(8, jobs=3) == 3
    assert par.worker_count(2, jobs=0) == 1
    monkeypatch.setenv("SLIDES_WORKERS", "1")
    assert par.worker_count() == 1
    monkeypatch.setenv("SLIDES_WORKERS", "two")
    with pytest.raises(ValidationError, match="SLIDES_WORKERS"):
        par.worker_count()
    with pytest.raises(ValidationError, match="at least 1"):
        par.worker_count(0)


def _square_sum(a, b):
    return float(np.sum(np.asarray(a) ** 2) + b)


def test_map_calls_keeps_the_job_order_for_any_worker_count():
    jobs = [(np.arange(i), i) for i in range(7)]
    want = [_square_sum(*j) for j in jobs]
    assert par.map_calls(_square_sum, jobs, workers=1) == want
    assert par.map_calls(_square_sum, jobs, workers=3) == want
    assert par._JOBS == {}


def test_without_worker_processes_the_jobs_run_here(monkeypatch):
    # a sandbox that cannot start processes: the same results, in this process
    def broken(*args, **kwargs):
        raise OSError("no processes here")

    monkeypatch.setattr(par, "ProcessPoolExecutor", broken)
    jobs = [(np.arange(i), i) for i in range(4)]
    assert par.map_calls(_square_sum, jobs, workers=2) == [_square_sum(*j) for j in jobs]
    assert par._JOBS == {}
