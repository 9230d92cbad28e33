"""Slow physics checks (run by .ci/run): FE oracle validation, modal-FE agreement,
convergence under mesh refinement and mode count."""

import pytest

from pantobench.plant import Catenary, Pantograph
from pantobench.plant.coupled import run
from pantobench.plant.statistics import statistics
from pantobench.plant.validation import Case, case_values

pytestmark = pytest.mark.slow

CAT = Catenary.preset("en50318-2002")
PAN = Pantograph.preset("en50318-2mass")


@pytest.fixture(scope="module")
def fe_records():
    return {v: run(CAT, PAN, v, model="fe") for v in (250, 300)}


def _stats(rec):
    return statistics(rec.contact_force, rec.dt, window=rec.in_window)


@pytest.mark.parametrize("speed", [250, 300])
def test_en50318_all_quantities_in_band_fe(fe_records, speed):
    case = Case(speed, "fe", case_values(fe_records[speed]))
    failed = {q: case.values[q] for q, v in case.verdicts().items() if v != "pass"}
    assert not failed, f"outside the EN 50318 bands at {speed} km/h: {failed}"


def test_modal_and_fe_agree_at_300(fe_records):
    fe = _stats(fe_records[300])
    modal = _stats(run(CAT, PAN, 300, model="modal"))
    assert modal.mean == pytest.approx(fe.mean, rel=0.01)
    assert modal.std == pytest.approx(fe.std, rel=0.03)


def test_fe_time_step_halving(fe_records):
    ref = _stats(fe_records[300])
    fine = _stats(run(CAT, PAN, 300, model="fe", dt=5e-4))
    assert fine.mean == pytest.approx(ref.mean, rel=0.02)
    assert fine.std == pytest.approx(ref.std, rel=0.02)


def test_fe_mesh_refinement(fe_records):
    ref = _stats(fe_records[300])
    fine = _stats(run(Catenary.preset("en50318-2002", element_length=0.1875), PAN, 300,
                      model="fe"))
    assert fine.mean == pytest.approx(ref.mean, rel=0.02)
    assert fine.std == pytest.approx(ref.std, rel=0.02)


def test_modal_more_modes():
    ref = _stats(run(CAT, PAN, 300))
    more = _stats(run(CAT, PAN, 300, modal_fmax=120.0))
    assert more.mean == pytest.approx(ref.mean, rel=0.02)
    assert more.std == pytest.approx(ref.std, rel=0.02)
