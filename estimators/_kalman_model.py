"""The Kalman estimators' model: pantograph + anti-alias filters + force model.

Continuous states ``s = [x, xf_1, xf_2, g]``: the pantograph ``x`` (2N,
relative to the static equilibrium under F0), the sensor's anti-alias filter
on each of the two measured channels (``xf_i``, ``aa_order`` states each;
:func:`estimators._sensor.sensor_chain`; none without a sensor or with
``aa_order = 0``) and the force model ``g`` whose first state is the force
deviation ``p = P - F0``::

    x'    = A x + B p
    xf_i' = Af xf_i + Bf (C_i x + D_i p) + Bf e_i      (e_i: the noise floor below)
    g'    = Ag g + Lg w,      E[w w'] = qg δ

discretised exactly at ``dt`` (:func:`~estimators._kalman_design.van_loan`).
The measurements are the filter outputs ``Cf xf_i`` (or ``C_i x + D_i p``
without a filter) with white noise, plus an optional dummy row on the
pantograph states.

Modelling choices
-----------------
* **Measurement noise**: ``acc_noise_std=None`` takes the data sheet's
  variance (:func:`estimators._sensor.noise_variance`: ``noise_rms²`` plus
  ``q²/12`` of the quantisation; 0.05 m/s² without a sensor, the plant's
  default noise); an explicit value overrides it on both channels.
* **Noise floor on the filter inputs** (:data:`FLOOR_FRACTION`): with the
  filter states, the only process noise enters through the force, six to ten
  integrations away from the deepest filter state; the steady-state
  predicted covariance is then singular to round-off (measured: four
  eigenvalues of 1e-15 relative on the ``seed`` preset with the default
  sensor) and neither the whitened basis nor the RTS gain ``P_post F'
  P_prior^-1`` exists. A white noise ``e_i`` on each filter input, of an
  intensity that adds ``FLOOR_FRACTION²`` (1e-4) of the channel's noise
  variance at the filter output, keeps it invertible. It stands for what the
  model leaves out between samples (the plant interpolates the acceleration
  linearly into its filter, the force is not a random walk). Measured effect
  on the steady-state force std (seed, default sensor): 4.073 N at 1e-2 vs
  4.073 N at 1e-3 and 4.082 N at 1e-1.
* **Wide prior**: :func:`augmented_model` with ``prior_force`` returns the
  stationary covariance of the same chain with the force model replaced by
  a stable one (the model's own for the Matérn force; a mean-reverting
  stand-in for the random walk, see :mod:`estimators.akf`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from plant import Pantograph
from plant.sensors import Accelerometer

from ._kalman_design import stationary_covariance, van_loan
from ._sensor import antialias_ss, noise_variance, sensor_chain

#: Noise floor on each anti-alias filter input, as a fraction of the channel's
#: measurement-noise std at the filter output (see the module docstring).
FLOOR_FRACTION = 1e-2


@dataclass(frozen=True)
class AugmentedModel:
    """A pantograph (+ sensor) augmented with a force model, continuous and discrete.

    Attributes
    ----------
    a, g, qc : ndarray
        Continuous model ``s' = a s + g w``, ``E[w w'] = qc δ``.
    h : ndarray
        Measurement matrix (the two channels, then the dummy row if any).
    f, q : ndarray
        Exact discretisation at ``dt``.
    r : ndarray
        Measurement noise covariance.
    force_index : int
        Index of ``p`` in the augmented state.
    n_plant : int
        Number of pantograph states (2N); they come first.
    n_filter : int
        Number of anti-alias filter states (both channels), after the pantograph's.
    prior : ndarray or None
        Wide prior covariance of the first sample (stationary covariance), if asked.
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
    n_filter: int = 0
    prior: np.ndarray | None = None


def channel_variance(sensor: Accelerometer | None, acc_noise_std: float | None) -> np.ndarray:
    """Per-channel noise variance: ``acc_noise_std²`` if given, else the data sheet's."""
    if acc_noise_std is not None:
        return np.full(2, float(acc_noise_std) ** 2)
    return noise_variance(sensor)


def augmented_model(model: Pantograph, dt: float, *, force_a, force_g, force_qc,
                    sensor: Accelerometer | None, acc_noise_std: float | None,
                    dummy_std: float | None, prior_force=None) -> AugmentedModel:
    """Pantograph + anti-alias filters + force model, exactly discretised.

    Parameters
    ----------
    model : Pantograph
        Nominal pantograph.
    dt : float
        Sample time (s).
    force_a, force_g : array_like, shape (r, r), (r, 1)
        Force model ``g' = force_a g + force_g w``; ``g[0] = p``.
    force_qc : float
        Intensity of ``w``.
    sensor : Accelerometer or None
        Its anti-alias filter goes into the model, its noise into ``r``.
    acc_noise_std : float or None
        Overrides the noise std of both channels (m/s²).
    dummy_std : float or None
        Std of a dummy zero measurement of the head-suspension deflection
        ``y_N - y_{N-1}`` (m); ``None``: no dummy row.
    prior_force : array_like, shape (r, r), optional
        Stable force dynamics for the wide prior: the prior is the stationary
        covariance of the chain with ``force_a`` replaced by it (same noise).
    """
    a, b, c, d = model.matrices()
    n0 = a.shape[0]
    a2, b2, c2, d2 = sensor_chain(a, b, c, d, sensor)
    n = a2.shape[0]
    nf = n - n0
    fa = np.atleast_2d(np.asarray(force_a, dtype=float))
    fg = np.asarray(force_g, dtype=float).reshape(-1, 1)
    r_f = fa.shape[0]
    size = n + r_f
    aa = np.zeros((size, size))
    aa[:n, :n] = a2
    aa[:n, n] = b2[:, 0]
    aa[n:, n:] = fa
    var = channel_variance(sensor, acc_noise_std)
    n_in = 1 + (2 if nf else 0)
    g = np.zeros((size, n_in))
    g[n:, 0] = fg[:, 0]
    qc = np.zeros((n_in, n_in))
    qc[0, 0] = float(force_qc)
    if nf:  # noise floor on each filter input (module docstring)
        af, bf, cf = antialias_ss(sensor)
        gain2 = (cf @ linalg.solve_continuous_lyapunov(af, -bf @ bf.T) @ cf.T).item()
        per = nf // 2
        for i in range(2):
            g[n0 + i * per:n0 + (i + 1) * per, 1 + i] = bf[:, 0]
            qc[1 + i, 1 + i] = FLOOR_FRACTION ** 2 * var[i] / gain2
    f, q = van_loan(aa, g, qc, dt)
    h = np.zeros((2, size))
    h[:, :n] = c2
    h[:, n] = d2[:, 0]
    rdiag = list(var)
    if dummy_std is not None:
        row = np.zeros((1, size))
        row[0, model.n - 1], row[0, model.n - 2] = 1.0, -1.0  # y_N - y_{N-1}
        h = np.vstack([h, row])
        rdiag.append(float(dummy_std) ** 2)
    prior = None
    if prior_force is not None:
        ap = aa.copy()
        ap[n:, n:] = np.atleast_2d(np.asarray(prior_force, dtype=float))
        prior = stationary_covariance(ap, g, qc)
    return AugmentedModel(a=aa, g=g, qc=qc, h=h, f=f, q=q, r=np.diag(rdiag), force_index=n,
                          n_plant=n0, n_filter=nf, prior=prior)
