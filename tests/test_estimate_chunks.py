"""Chunked estimation (pantobench.estimate.estimate_chunked) equals the one-shot estimate.

Every registered estimator runs on a record once whole and once in chunks
with the default overlaps: online estimators on 100 s in 30 s chunks after a
60 s warm-up; offline ones (smoothers) on 200 s in 40 s chunks with 60 s
before and after. The stated tolerance: the two forces differ by at most
``FORCE_TOL_N`` = 0.25 N anywhere, 1 % of the record's σ of about 25 N (the
built-in estimators measure ~0.03 N online, up to ~0.08 N offline). Without
overlap the difference is far larger, so the tolerance cannot hide a join.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantobench import estimators
from pantobench.estimate import (
    DEFAULT_OFFLINE_OVERLAP_S,
    DEFAULT_OVERLAP_S,
    _bounds,
    estimate_chunked,
)
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

DT = 1e-3
FORCE_TOL_N = 0.25
#: (record length, chunk length, overlap) in seconds, online and offline
PLAN = {True: (100.0, 30.0, DEFAULT_OVERLAP_S), False: (200.0, 40.0, DEFAULT_OFFLINE_OVERLAP_S)}


@pytest.fixture(scope="module")
def records():
    return {online: synthetic_training(Pantograph.preset("seed"), DT, seed=4242,
                                       duration=PLAN[online][0], sensor=Accelerometer())
            for online in (True, False)}


def _fitted(name):
    return estimators.get(name)().fit(Pantograph.preset("seed"), DT, sensor=Accelerometer())


@pytest.mark.parametrize("name", estimators.names())
def test_chunked_equals_one_shot(records, name):
    est = _fitted(name)
    online = est.all_tags()["online"]
    record = records[online]
    _, chunk_s, overlap_s = PLAN[online]
    overlap = int(round(overlap_s / DT))
    whole = est.estimate(record.acc, record.static_force)
    force, variance = estimate_chunked(est, record.acc, record.static_force,
                                       int(round(chunk_s / DT)), overlap,
                                       lookahead=0 if online else overlap)
    assert np.abs(force - whole.force).max() <= FORCE_TOL_N
    if whole.variance is None:
        assert variance is None
    else:
        np.testing.assert_allclose(variance, whole.variance, rtol=0.01)


def test_chunks_agree_with_the_offset_estimate(records):
    # a sensor stating a zero-g offset: akf removes the offsets' running mean, whose
    # memory its loose dummy stretches; the default 60 s warm-up still joins within
    # the tolerance (30 s left ~5 N on a 200 s record)
    est = estimators.get("akf")().fit(Pantograph.preset("seed"), DT,
                                      sensor=Accelerometer(zero_g_offset=0.5))
    record = records[True]
    acc = record.acc + np.array([0.1, -0.1])
    whole = est.estimate(acc, record.static_force).force
    force, _ = estimate_chunked(est, acc, record.static_force, int(round(30.0 / DT)),
                                int(round(DEFAULT_OVERLAP_S / DT)), lookahead=0)
    assert np.abs(force - whole).max() <= FORCE_TOL_N


def test_overlap_is_what_makes_chunks_agree(records):
    est = _fitted("akf")
    record = records[True]
    chunk = int(round(PLAN[True][1] / DT))
    whole = est.estimate(record.acc, record.static_force).force
    cold, _ = estimate_chunked(est, record.acc, record.static_force, chunk, overlap=0)
    assert np.abs(cold - whole).max() > 4 * FORCE_TOL_N
    first = _bounds(whole.size, chunk)[1]
    np.testing.assert_array_equal(cold[:first], whole[:first])  # first chunk: same input


@pytest.mark.parametrize("n, chunk", [(10, 3), (100_000, 30_000), (5, 100), (7, 7)])
def test_bounds_tile_the_record(n, chunk):
    edges = _bounds(n, chunk)
    assert edges[0] == 0 and edges[-1] == n
    sizes = np.diff(edges)
    assert sizes.max() <= chunk and sizes.max() - sizes.min() <= 1
    assert len(sizes) == -(-n // chunk)
