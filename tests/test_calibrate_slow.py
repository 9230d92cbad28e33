"""Slow statistical check of the identification: 50 seeded rig tests of pantographs ±30 % off.

Round trip of issue 16: 60 s random test at default noise, start values the
nominal preset, truth drawn ±30 % (uniform) from it. The 95 % intervals must
cover the truth in 0.90-0.98 of the cases (pooled over the identified
parameters), and the identified values must be within 2 % on the head mass and
its suspension and within 5 % on the other masses and stiffnesses.
"""

import numpy as np
import pytest

from pantobench.calibration import identify
from pantobench.calibration.identify import parameter_names, parameter_vector
from pantobench.plant import Accelerometer, Pantograph
from pantobench.plant.rig import simulate_rig

pytestmark = pytest.mark.slow


def test_fifty_seeded_round_trips_cover_and_meet_the_accuracy_targets():
    base, sensor = Pantograph.preset("benchmark-3mass"), Accelerometer()
    hits, worst = [], {}
    for seed in range(50):
        truth = base.perturbed(0.3, rng=1000 + seed)
        cal = identify(simulate_rig(truth, sensor=sensor, seed=1000 + seed), base, sensor)
        assert cal.chi2_red < 1.3
        full = dict(zip(parameter_names(3), parameter_vector(truth), strict=True))
        err = np.log(cal.values) - np.log([full[k] for k in cal.names])
        hits += list(np.abs(err) <= 1.959964 * cal.rel_std)
        for k, e in zip(cal.names, np.abs(err), strict=True):
            worst[k] = max(worst.get(k, 0.0), e)
    assert 0.90 <= np.mean(hits) <= 0.98
    assert max(worst["m3"], worst["k3"], worst["c3"]) < 0.02
    assert max(worst[k] for k in ("m1", "m2", "k1", "k2")) < 0.05
