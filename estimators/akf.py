"""Augmented Kalman filter (AKF): the contact force as a random-walk state.

Method
------
The pantograph states ``x`` (2N: positions then velocities of the N masses,
relative to the static equilibrium under F0) are augmented with the force
deviation ``p = P - F0``, modelled as a random walk::

    d/dt [x; p] = [[A, B], [0, 0]] [x; p] + [0; 1] w,   E[w w'] = q δ,
    q = force_rw_std²  (N²/s)

discretised exactly at ``dt`` (Van Loan: the mean propagation is the
zero-order-hold discretisation of ``(A, B)``, the process noise the exact
integral of the random walk through the pantograph). The measurements are
the two top-mass accelerations and a *dummy* measurement::

    z = [a_{N-1}, a_N, 0],   H = [[C, D], [e_N - e_{N-1}, 0]]

the dummy says that the head-suspension deflection ``y_N - y_{N-1}`` is zero
(around its static value) with standard deviation ``dummy_std``.

Why the dummy row: the mean of P is invisible in accelerations (every channel
from P has a double zero at s = 0), so ``[x; p] = [-A^-1 B; 1]`` is an
unobservable mode of the augmented pair at s = 0 (rank 2N of 2N+1); on the
unit circle after discretisation, the Riccati equation then has no stabilising
solution. The dummy row observes the static deflection caused by ``p`` and
makes the pair observable (Naets, Cuadrado & Desmet 2015). It acts as a
high-pass on the force estimate: the looser ``dummy_std``, the lower the
corner (and the slower the filter's slowest pole).

The filter runs in steady state (``method="fast"``, the default): the gain
comes from the discrete algebraic Riccati equation and the filter is applied
to the whole record as a linear time-invariant recursion
(:mod:`estimators._kalman`). The prior of the first sample is ``N(0,
P_inf)`` (static equilibrium, with the steady-state uncertainty), from which
the time-varying Kalman filter keeps ``P = P_inf``: the fast path is the exact
Kalman filter, not an approximation after a transient. ``method="filterpy"``
runs filterpy's ``KalmanFilter`` predict/update loop on the same model
(slow; for tests and benchmarks). The estimate is causal.

References
----------
Lourens, E., Reynders, E., De Roeck, G., Degrande, G., Lombaert, G. (2012).
An augmented Kalman filter for force identification in structural dynamics.
Mechanical Systems and Signal Processing 27, 446-460.

Naets, F., Cuadrado, J., Desmet, W. (2015). Stable force identification in
structural dynamics using Kalman filtering and dummy-measurements.
Mechanical Systems and Signal Processing 50-51, 235-248.

Defaults
--------
``force_rw_std = 50 N/sqrt(s)`` and ``dummy_std = 200 N / k_N`` (the
deflection of the head suspension, stiffness ``k_N``, under 200 N): chosen on
the tuning records ``synthetic_training(model, 1e-3, seed=0, 1, 2)`` of the
three presets (never the scoring seeds). There the mean dynamic NRMSE is 0.040
at the defaults and stays within 0.036-0.054 over ``force_rw_std`` 20-100
N/sqrt(s) and dummy forces 100-400 N: the choice is not critical. A
200 N equivalent is several times the force's standard deviation
(25-40 N in EN 50367 terms), so the dummy only pins the drift the
accelerations cannot see. Expressing the default through ``k_N`` keeps it
meaningful across presets whose head springs differ by a factor 44
(160 N/m in ``seed`` to 7000 N/m in ``benchmark-3mass``).

Assumptions
-----------
Linear nominal model known exactly; white accelerometer noise of
``acc_noise_std`` on both channels; the record starts at the static
equilibrium under F0; the mean force is the F0 prior.

Known failure modes
-------------------
- The mean and the slow part of P are set by the prior and the dummy, not by
  the data: force content well below the dummy corner (a fraction of a Hz
  with the defaults) is attenuated; a drifting mean is not followed.
- Model errors (head mass above all, see DESIGN §3) bias the force at and
  above the head-suspension resonance one for one.
- A random walk is a poor model of a band-limited force: too small a
  ``force_rw_std`` lags the force, too large a one passes accelerometer noise
  times the head mass.
- Accelerometer bias: a constant offset on the head channel enters the force
  estimate through the direct feedthrough (m_N times the bias) until the
  dummy pulls it back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plant import Pantograph
from plant.sensors import Accelerometer

from . import _kalman
from . import _validate as check
from .base import Estimate, ForceEstimator, TrainingData

#: Dummy-measurement default, as a force: ``dummy_std = DUMMY_FORCE / k_N``.
DUMMY_FORCE = 200.0


@dataclass(frozen=True)
class AugmentedModel:
    """A pantograph augmented with a force model, continuous and discrete.

    Attributes
    ----------
    a, g, qc : ndarray
        Continuous model ``s' = a s + g w``, ``E[w w'] = qc δ``.
    h : ndarray
        Measurement matrix (acceleration rows, then the dummy row if any).
    f, q : ndarray
        Exact discretisation at ``dt``.
    r : ndarray
        Measurement noise covariance.
    force_index : int
        Index of ``p`` in the augmented state.
    n_plant : int
        Number of pantograph states (2N).
    """

    a: np.ndarray
    g: np.ndarray
    qc: np.ndarray
    h: np.ndarray
    f: np.ndarray
    q: np.ndarray
    r: np.ndarray
    force_index: int
    n_plant: int


def random_walk_model(model: Pantograph, dt: float, *, force_rw_std: float,
                      acc_noise_std: float, dummy_std: float | None) -> AugmentedModel:
    """The AKF model: pantograph + random-walk force, with or without the dummy row.

    Parameters
    ----------
    model : Pantograph
        Nominal pantograph.
    dt : float
        Sample time (s).
    force_rw_std : float
        Random-walk intensity of ``p`` (N/sqrt(s)).
    acc_noise_std : float
        Accelerometer noise std (m/s²).
    dummy_std : float or None
        Std of the dummy deflection measurement (m); ``None``: no dummy row
        (the pair is then not observable; for the observability tests).
    """
    a, b, c, d = model.matrices()
    n = a.shape[0]
    nm = model.n
    aa = np.zeros((n + 1, n + 1))
    aa[:n, :n] = a
    aa[:n, n] = b[:, 0]
    g = np.zeros((n + 1, 1))
    g[n, 0] = 1.0
    qc = np.array([[force_rw_std ** 2]])
    f, q = _kalman.van_loan(aa, g, qc, dt)
    h = np.zeros((2, n + 1))
    h[:, :n] = c
    h[:, n] = d[:, 0]
    rdiag = [acc_noise_std ** 2] * 2
    if dummy_std is not None:
        row = np.zeros((1, n + 1))
        row[0, nm - 1], row[0, nm - 2] = 1.0, -1.0  # y_N - y_{N-1}
        h = np.vstack([h, row])
        rdiag.append(dummy_std ** 2)
    return AugmentedModel(a=aa, g=g, qc=qc, h=h, f=f, q=q, r=np.diag(rdiag),
                          force_index=n, n_plant=n)


#: Values of the ``method`` parameter.
METHODS = ("fast", "filterpy")


class AugmentedKalmanFilter(ForceEstimator):
    """Augmented Kalman filter with a random-walk force and a dummy
    head-suspension deflection measurement (causal).

    Parameters
    ----------
    force_rw_std : float
        Random-walk intensity of the force deviation (N/sqrt(s)).
    acc_noise_std : float
        Accelerometer white-noise std, both channels (m/s²).
    dummy_std : float or None
        Std of the dummy zero measurement of the head-suspension deflection
        ``y_N - y_{N-1}`` (m). ``None``: ``200 N / k_N``.
    method : {"fast", "filterpy"}
        ``"fast"``: steady-state gain, vectorised LTI recursion.
        ``"filterpy"``: filterpy's predict/update loop (same result, slow).

    Attributes
    ----------
    kalman_ : estimators._kalman.SteadyStateKalman
        The steady-state design (gain, covariances).
    augmented_ : AugmentedModel
        The augmented model.
    dummy_std_ : float
        The dummy std used (m).
    """

    tags = {
        "online": True,
        "uses_prior": True,
        "needs_training": False,
        "stochastic": False,
        "reference": "Lourens et al. 2012 (MSSP 27); Naets, Cuadrado & Desmet 2015 (MSSP 50-51)",
    }

    _smoother = False

    def __init__(self, force_rw_std: float = 50.0, acc_noise_std: float = 0.05,
                 dummy_std: float | None = None, method: str = "fast"):
        self.force_rw_std = force_rw_std
        self.acc_noise_std = acc_noise_std
        self.dummy_std = dummy_std
        self.method = method

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        q = check.positive("force_rw_std", self.force_rw_std)
        r = check.positive("acc_noise_std", self.acc_noise_std)
        check.option("method", self.method, METHODS)
        if self.dummy_std is None:
            dummy = DUMMY_FORCE / model.stiffness[-1]
        else:
            dummy = check.positive("dummy_std", self.dummy_std)
        aug = random_walk_model(model, dt, force_rw_std=q, acc_noise_std=r, dummy_std=dummy)
        self.kalman_ = _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r,
                                                        smoother=self._smoother)
        self.augmented_ = aug
        self.dummy_std_ = dummy

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        ss, aug = self.kalman_, self.augmented_
        z = np.column_stack([acc, np.zeros(acc.shape[0])])
        i, n = aug.force_index, aug.n_plant
        if check.option("method", self.method, METHODS) == "fast":
            if self._smoother:
                _, x = ss.filter_smooth(z)
                var = ss.smoothed_variance(z.shape[0], i)
            else:
                x, _ = ss.filter(z)
                var = np.full(z.shape[0], ss.P_post[i, i])
        else:
            x_post, p_post, x_s, p_s = ss.reference(z, smoother=self._smoother)
            x, p = (x_s, p_s) if self._smoother else (x_post, p_post)
            var = p[:, i, i].copy()
        return Estimate(force=static_force + x[:, i], states=np.ascontiguousarray(x[:, :n]),
                        variance=var)
