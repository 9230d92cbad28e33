"""The Kalman estimators' model: pantograph + sensor front end + force model + offsets.

Continuous states ``s = [x, xf_1, xf_2, g, b]``: the pantograph ``x`` (2N,
relative to the static equilibrium under F0), the sensor's anti-alias filter
on each of the two measured channels (``xf_i``, ``aa_order`` states each,
plus ``ac_order`` for an AC-coupled sensor's high-pass;
:func:`estimators._sensor.sensor_chain`; none without a sensor or without
either filter) and the force model ``g`` whose first state is the force
deviation ``p = P - F0``, then optionally one offset ``b_i`` per channel
(a DC-coupled sensor's unknown offset)::

    x'    = A x + B p
    xf_i' = Af xf_i + Bf (C_i x + D_i p) + Bf e_i      (e_i: the noise floor below)
    g'    = Ag g + Lg w,      E[w w'] = qg δ
    b_i'  = w_i,              E[w_i w_i'] = qb_i δ  (offsets; in channel i's measurement)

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
  integrations away from the deepest filter state; the steady-state predicted
  covariance is then singular to round-off and neither the whitened basis nor
  the RTS gain ``P_post F' P_prior^-1`` exists. A white noise ``e_i`` on each
  filter input, of an intensity that adds ``FLOOR_FRACTION²`` (1e-4) of the
  channel's noise variance at the filter output, keeps it invertible. It
  stands for what the model leaves out between samples (the plant interpolates
  the acceleration linearly into its filter, the force is not a random walk).
  It is far below the measurement noise, so the steady-state force std hardly
  depends on it over a factor of ten either way.
* **Offsets** (``bias_corner``): one random-walk state per channel, added to
  the measurement after the anti-alias filter, of intensity
  ``(2π bias_corner)² var dt`` (:func:`offset_walk`: the offset estimate
  then follows the channel's content below about ``bias_corner``, whatever
  the noise and rate); wide prior std :data:`BIAS_PRIOR_STD`, independent
  of the pantograph's state. None for an AC-coupled sensor, whose coupling
  blocks the offset. What is identifiable: the offsets are observable from
  the accelerations (the PBH test without the dummy row leaves exactly one
  unobservable direction at z = 1, the force mean, with no offset
  component), but a force parabola ``p = κ t²/2`` gives the constant
  accelerations ``κ (c_{N-1}, c_N)``, ``c_i`` the static compliance of mass
  ``i`` (its static deflection per unit force; ``tests/test_bias.py``):
  an offset pair along ``(c_{N-1}, c_N)`` is told from a quadratically
  growing force only by the force prior (the dummy, the Matérn model). On
  ``seed`` ``c_{N-1}/c_N = 0.03`` (soft head spring), so that direction is
  nearly "an offset on the head channel"; on a 4 s record switched on
  mid-run the smoother misplaces it by about 0.01 m/s² and the force error
  is a slow trend (``benchmarks/bench_bias.py`` measures what it costs).
* **Wide prior**: :func:`augmented_model` with ``prior_force`` returns the
  stationary covariance of the same chain with the force model replaced by
  a stable one (the model's own for the Matérn force; a mean-reverting
  stand-in for the random walk, see :mod:`estimators.akf`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from pantobench.estimators._kalman_design import stationary_covariance, van_loan
from pantobench.estimators._sensor import front_end_ss, noise_variance, sensor_chain
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

#: Noise floor on each anti-alias filter input, as a fraction of the channel's
#: measurement-noise std at the filter output (see the module docstring).
FLOOR_FRACTION = 1e-2
#: Std of each channel's offset in the wide prior of the first sample (m/s²):
#: about 1 g, so that a gravity left in a channel is inside the prior, as is
#: any MEMS zero-g offset (tens of mg). A prior that is not wide against the
#: offset pulls the estimate toward zero, and the smoothers pay for it: with
#: 1 m/s², a 0.5 m/s² offset cost ``gplfm`` 1.22x and ``akf-rts`` 0.95x of
#: their offset-free score at 300 km/h (sensors-study scenario, 3 draws); at
#: 10 m/s² both are unchanged by a 0.1 or 0.5 m/s² offset to four digits
#: (``make study-sensors``). The offsets are observable, so the data,
#: not the prior, set them; a wider prior only costs round-off.
BIAS_PRIOR_STD = 10.0
#: Default bandwidth of the offset states (Hz); see the module docstring.
BIAS_CORNER = 0.03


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
    n_bias : int
        Number of channel-offset states (0 or 2); they come last.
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
    n_bias: int = 0

    @property
    def bias_slice(self) -> slice:
        """Indices of the channel-offset states (empty without them)."""
        size = self.a.shape[0]
        return slice(size - self.n_bias, size)


def channel_variance(sensor: Accelerometer | None, acc_noise_std: float | None) -> np.ndarray:
    """Per-channel noise variance: ``acc_noise_std²`` if given, else the data sheet's."""
    if acc_noise_std is not None:
        return np.full(2, float(acc_noise_std) ** 2)
    return noise_variance(sensor)


def augmented_model(model: Pantograph, dt: float, *, force_a, force_g, force_qc,
                    sensor: Accelerometer | None, acc_noise_std: float | None,
                    dummy_std: float | None, prior_force=None,
                    bias_corner: float | None = None,
                    bias_prior_std: float = BIAS_PRIOR_STD) -> AugmentedModel:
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
    bias_corner : float or None
        ``None``: no offset states. A positive value (Hz) appends one offset
        per channel, a random walk ``b_i' = w_i`` added to the channel's
        measurement after the anti-alias filter (where the sensor adds it),
        of intensity ``q_i = (2π bias_corner)² var_i dt`` (:func:`offset_walk`):
        the bandwidth of a random walk tracked in white noise of variance
        ``var_i`` per sample is ``sqrt(q_i / (var_i dt))``, so the offset
        estimate follows the channel's content below about ``bias_corner``
        whatever the noise and the rate. Must be positive: a constant offset
        (no walk) is a marginal mode no process noise reaches, and the
        steady-state filter would not be stable. Ignored for an AC-coupled
        sensor (``sensor.ac_order > 0``): its coupling blocks the offset, so
        the record has none (:mod:`plant.sensors`).
    bias_prior_std : float
        Std of each offset in the wide prior (m/s²), independent of the
        pantograph's state (:data:`BIAS_PRIOR_STD`).

    Returns
    -------
    AugmentedModel
        States ``[x, xf_1, xf_2, g, b_1, b_2]`` (the offsets only with
        ``bias_corner``).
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
    n_in = 1 + (2 if nf and sensor.aa_order else 0)
    g = np.zeros((size, n_in))
    g[n:, 0] = fg[:, 0]
    qc = np.zeros((n_in, n_in))
    qc[0, 0] = float(force_qc)
    if nf and sensor.aa_order:  # noise floor on each filter input (module docstring)
        af, bf, cf, _ = front_end_ss(sensor)
        gain2 = (cf @ linalg.solve_continuous_lyapunov(af, -bf @ bf.T) @ cf.T).item()
        per = nf // 2
        for i in range(2):
            g[n0 + i * per:n0 + (i + 1) * per, 1 + i] = bf[:, 0]
            qc[1 + i, 1 + i] = FLOOR_FRACTION ** 2 * var[i] / gain2
    prior = None
    if prior_force is not None:
        ap = aa.copy()
        ap[n:, n:] = np.atleast_2d(np.asarray(prior_force, dtype=float))
        prior = stationary_covariance(ap, g, qc)
    h = np.zeros((2, size))
    h[:, :n] = c2
    h[:, n] = d2[:, 0]
    nb = 0
    if bias_corner is not None and not (sensor is not None and sensor.ac_order):
        aa, g, qc, h, prior = _with_offsets(aa, g, qc, h, prior,
                                            offset_walk(bias_corner, var, dt),
                                            float(bias_prior_std))
        nb = 2
    f, q = van_loan(aa, g, qc, dt)
    rdiag = list(var)
    if dummy_std is not None:
        row = np.zeros((1, aa.shape[0]))
        row[0, model.n - 1], row[0, model.n - 2] = 1.0, -1.0  # y_N - y_{N-1}
        h = np.vstack([h, row])
        rdiag.append(float(dummy_std) ** 2)
    return AugmentedModel(a=aa, g=g, qc=qc, h=h, f=f, q=q, r=np.diag(rdiag), force_index=n,
                          n_plant=n0, n_filter=nf, prior=prior, n_bias=nb)


def offset_walk(corner: float, var, dt: float) -> np.ndarray:
    """Random-walk intensity per channel (m/s²/√s) of an offset tracked up to ``corner``.

    A random walk of intensity ``q`` observed in white noise of variance
    ``var`` per sample of ``dt`` (continuous intensity ``var dt``) is tracked
    by the steady-state Kalman filter with a first-order bandwidth of
    ``sqrt(q / (var dt))`` rad/s (the scalar continuous Riccati equation), so
    ``sqrt(q) = 2π corner sqrt(var dt)``.

    Parameters
    ----------
    corner : float
        Bandwidth of the offset estimate (Hz), positive.
    var : array_like
        Measurement-noise variance per channel (m²/s⁴).
    dt : float
        Sample time (s).

    Returns
    -------
    ndarray
        ``2π corner sqrt(var dt)`` per channel.
    """
    corner = float(corner)
    if not corner > 0 or not np.isfinite(corner):
        raise ValueError(f"bias_corner must be positive (Hz), got {corner!r}")
    return 2.0 * np.pi * corner * np.sqrt(np.asarray(var, dtype=float) * dt)


def _with_offsets(a, g, qc, h, prior, walk_std, prior_std: float):
    """Append a random-walk offset per measured channel (see :func:`augmented_model`)."""
    if not prior_std > 0 or not np.isfinite(prior_std):
        raise ValueError(f"bias_prior_std must be positive (m/s²), got {prior_std!r}")
    size, m = a.shape[0], h.shape[0]
    nw = g.shape[1]
    a2 = np.zeros((size + m, size + m))
    a2[:size, :size] = a
    g2 = np.zeros((size + m, nw + m))
    g2[:size, :nw] = g
    g2[size:, nw:] = np.eye(m)
    qc2 = linalg.block_diag(qc, np.diag(np.broadcast_to(walk_std, (m,)) ** 2))
    h2 = np.hstack([h, np.eye(m)])
    if prior is not None:  # the offsets are independent of the pantograph's motion
        prior = linalg.block_diag(prior, prior_std ** 2 * np.eye(m))
    return a2, g2, qc2, h2, prior
