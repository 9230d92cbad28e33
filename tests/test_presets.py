"""Every catenary preset x pantograph preset x drive runs with default arguments."""

import numpy as np
import pytest

from pantobench.plant import Catenary, Pantograph, preset_names
from pantobench.plant.catenary import PRESETS
from pantobench.plant.coupled import _slackens, default_x_start, run
from pantobench.plant.drive import simulate
from pantobench.plant.fe import FESolver
from pantobench.plant.newmark import Newmark
from pantobench.plant.solver import locate

CATENARIES = sorted(PRESETS)
PANTOGRAPHS = preset_names()
SPEED = 250.0


def test_presets_are_the_known_ones():
    # guards the parametrisation below against a preset list that silently empties
    assert set(CATENARIES) == {"en50318-2002", "benchmark-2015"}
    assert set(PANTOGRAPHS) == {"seed", "benchmark-3mass", "en50318-2mass"}


@pytest.mark.parametrize("cat_name", CATENARIES)
@pytest.mark.parametrize("pan_name", PANTOGRAPHS)
@pytest.mark.parametrize("drive", ["run", "replay", "coupled"])
def test_default_arguments_run(cat_name, pan_name, drive):
    cat, pan = Catenary.preset(cat_name), Pantograph.preset(pan_name)
    if drive == "run":
        rec = run(cat, pan, SPEED)
    else:
        rec, data = simulate(cat, pan, SPEED, mode=drive)
        assert data.in_window.any() and np.isfinite(data.acc).all()
        assert data.static_force == pan.static_force
    assert rec.x[0] == default_x_start(cat, pan)
    assert rec.x[0] < rec.window[0] and rec.x[-1] >= rec.window[1]
    assert np.isfinite(rec.contact_force).all()
    # a sane contact: mean about F0 over the window, the wire is really lifted
    win = rec.contact_force[rec.in_window]
    assert abs(win.mean() - rec.static_force) < 0.1 * rec.static_force
    assert rec.max_support_uplift() > 0.02


@pytest.mark.parametrize("cat_name", CATENARIES)
def test_default_start_is_between_droppers_with_no_slack_and_run_in(cat_name):
    cat = Catenary.preset(cat_name)
    pan = Pantograph.preset("en50318-2mass")
    x0 = default_x_start(cat, pan)
    d = cat.dropper_positions
    j = np.searchsorted(d, x0)
    # strictly inside a bay of one span, at its middle
    assert 0 < j < d.size and d[j - 1] < x0 < d[j]
    assert np.floor(d[j - 1] / cat.span) == np.floor(d[j] / cat.span)
    assert x0 == pytest.approx(0.5 * (d[j - 1] + d[j]))
    assert cat.span <= x0 < 2 * cat.span  # clear of the anchoring, then the first bay
    # at least 2.5 spans of run-in before the default window
    assert (cat.n_spans // 2 - 1) * cat.span - x0 > 2.5 * cat.span
    # the FE oracle's own static state there has every dropper taut, so a
    # model="fe" run starts too (checked without running it)
    fe = FESolver(cat, Newmark(1e-3))
    _, s = fe.set_static_load(locate(cat.mesh, x0), pan.static_force)
    assert not _slackens(cat, s)


def test_benchmark_2015_first_bay_and_supports_slacken_a_dropper():
    """Why the rule tests each bay: on benchmark-2015 the support and the first
    bay of the second span slacken the dropper next to the support."""
    cat = Catenary.preset("benchmark-2015")
    pan = Pantograph.preset("en50318-2mass")
    for x in (55.0, 57.0, 60.0, 0.5 * (59.5 + 65.25)):
        with pytest.raises(ValueError, match="slackens a dropper"):
            run(cat, pan, SPEED, x_start=x)
    assert default_x_start(cat, pan) == 0.5 * (65.25 + 71.0)


def test_default_start_follows_a_custom_window():
    cat = Catenary.preset("en50318-2002")
    pan = Pantograph.preset("en50318-2mass")
    # window starting inside the second span: the last bay before it
    x0 = default_x_start(cat, pan, window=(75.0, 200.0))
    assert x0 == pytest.approx(0.5 * (64.5 + 70.875))
    # window inside the first span: bays before the second span, last first
    x0 = default_x_start(cat, pan, window=(50.0, 200.0))
    assert x0 == pytest.approx(0.5 * (42.75 + 49.125))
    with pytest.raises(ValueError, match="no dropper bay before the report window"):
        default_x_start(cat, pan, window=(5.0, 200.0))


def test_simulate_cli_default_arguments_on_benchmark_2015(capsys):
    from pantobench.cli import main

    assert main(["simulate", "--speed", "250", "--catenary", "benchmark-2015"]) == 0
    assert "benchmark-2015" in capsys.readouterr().out
