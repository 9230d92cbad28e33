"""Augmented Kalman filter + Rauch-Tung-Striebel smoother (offline).

Method
------
The model of :mod:`estimators.akf` (pantograph states augmented with a
random-walk force deviation ``p = P - F0``, exact discretisation, the two
top-mass accelerations plus a dummy zero measurement of the head-suspension
deflection) followed by the RTS backward pass, so the estimate at sample k
uses the whole record.

In steady state the RTS gain ``G = P_post F' P_prior^-1`` is constant, and the
backward pass ``xs[k] = x_post[k] + G (xs[k+1] - F x_post[k])`` is an
anti-causal LTI filter; the default ``method="fast"`` runs it vectorised
(:mod:`estimators._kalman`), exact for the prior ``N(0, P_inf)`` of the first
sample (see :mod:`estimators.akf`). The smoothed force variance is computed
exactly, including its rise towards the filtered value at the end of the
record. ``method="filterpy"`` runs filterpy's ``KalmanFilter`` loop and
``rts_smoother`` on the same model.

References
----------
Rauch, H. E., Tung, F., Striebel, C. T. (1965). Maximum likelihood estimates
of linear dynamic systems. AIAA Journal 3(8), 1445-1450.

Naets, F., Cuadrado, J., Desmet, W. (2015). Stable force identification in
structural dynamics using Kalman filtering and dummy-measurements.
Mechanical Systems and Signal Processing 50-51, 235-248.

Defaults
--------
The same as ``akf`` (``force_rw_std = 50 N/sqrt(s)``, dummy ``200 N / k_N``),
so that the two differ only by the backward pass. On the tuning records
(seeds 0, 1, 2 of the three presets) the smoother scores a mean dynamic NRMSE
of 0.030 at these defaults; the best point of the tuning grid (20 N/sqrt(s),
100 N) scores 0.027.

Assumptions and known failure modes
-----------------------------------
As :mod:`estimators.akf`, and: offline only (the whole record is needed);
the last ~1 s of the record is only filtered, not smoothed (the smoothed
variance shows it).
"""

from __future__ import annotations

from .akf import AugmentedKalmanFilter


class AugmentedKalmanSmoother(AugmentedKalmanFilter):
    """Augmented Kalman filter with a random-walk force and a dummy
    measurement, followed by the RTS smoother (offline).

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
        ``"fast"``: steady-state filter and smoother as LTI recursions.
        ``"filterpy"``: filterpy's loop and ``rts_smoother`` (slow).

    Attributes
    ----------
    kalman_ : estimators._kalman.SteadyStateKalman
        The steady-state design (gains, covariances, smoother gain).
    augmented_ : estimators.akf.AugmentedModel
        The augmented model.
    dummy_std_ : float
        The dummy std used (m).
    """

    tags = {  # the rest (uses_prior, uses_sensor, ...) is inherited from akf
        "online": False,
        "reference": "Rauch, Tung & Striebel 1965 (AIAA J 3); Naets et al. 2015 (MSSP 50-51)",
    }

    _smoother = True
