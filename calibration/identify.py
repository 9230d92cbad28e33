"""Identify the masses, stiffnesses and dampers of a pantograph from a rig test.

Why the frequency domain: a periodic rig test (:mod:`plant.rig`) gives, after
the start-up transient, responses on each DFT line that are free of leakage
and of any assumption about the force between samples, and the period-to-
period scatter gives every line's noise covariance directly
(:mod:`calibration.frf`). The fit is then a weighted least-squares problem
over a few hundred lines, milliseconds per evaluation, where a time-domain
output-error fit would simulate the whole record per evaluation, need the
unknown initial state, and rely on a model of the force between samples. The
sensor's anti-alias filter and the load cell's filter are in the model
(:mod:`calibration.model`) as known data-sheet responses.

Estimator: the errors-in-variables weighted least squares of Pintelon &
Schoukens (2012, sections 7.2-7.3, the "sample maximum likelihood" form):
on line ``k`` the residual ``e_k = Ȳ_k - H_k(θ) Ū_k`` (two channels) has
covariance ``Σ_k = C_YY - H C_UY - C_YU Hᴴ + H C_UU Hᴴ`` from the measured
noise of force *and* accelerations, and ``Σ_k^{-1/2} e_k`` is whitened.
``θ`` are the natural logs of the parameters (positivity for free; the
covariance of logs is the relative covariance), minimised by
``scipy.optimize.least_squares`` from the start model. Parameters whose start
value is 0 (a free-floating frame, ``stiffness[0] = 0``) are held at 0. The
static uplift is not seen by a dynamic test and is kept from the start model.

Covariance: ``(JᵀJ)^{-1}`` with ``J`` the Jacobian of the whitened residuals
(central differences) at the optimum — the inverse Fisher information of the
Gaussian line errors — multiplied by the reduced χ² when that exceeds 1
(a misfit widens the intervals, never narrows them).

Identifiability is checked from the Fisher information, not assumed: a
parameter whose relative standard deviation exceeds :data:`MAX_REL_STD` (or
that drifts towards 0 or infinity, a singular information) is not identified
by the test at all; it is held at its start value and the rest refitted. A
parameter whose relative standard deviation exceeds :data:`POOR_REL_STD` is
flagged, and so is any eigen-direction of the information whose standard
deviation does (a combination the test cannot separate), naming the
parameters it involves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from pantobench.calibration.frf import MeasuredFRF, measured_frf
from pantobench.calibration.model import chain_frf, filters
from pantobench.plant import Accelerometer, Pantograph
from pantobench.plant.rig import LoadCell, RigRecord
from pantobench.plant.validate import InputError

#: A relative standard deviation above this marks a parameter (or direction) poorly identified.
POOR_REL_STD = 0.10
#: A parameter with a larger relative std is not identified at all: held at its start value.
MAX_REL_STD = 1.0
#: A reduced chi-square above this is a misfit (model or noise description wrong).
CHI2_WARN = 1.5
#: Stage 1 of the fit keeps every parameter within this factor of its start value.
START_FACTOR = 4.0
#: Further starts tried when the fit ends in a misfit.
RESTARTS = 8
#: Periods dropped for the transient: the start model's slowest decay must fall by exp(-this).
SETTLE_E_FOLDS = 10.0
#: Relative step of the central-difference Jacobian in log-parameters.
JAC_STEP = 1e-5
#: 95 % two-sided normal quantile.
Z95 = 1.959963984540054


def parameter_names(n: int) -> tuple[str, ...]:
    """``m1..mN, k1..kN, c1..cN``: masses, stiffnesses, dampers, frame first.

    Parameters
    ----------
    n : int
        Number of masses.

    Returns
    -------
    tuple of str
    """
    return tuple(f"{g}{i + 1}" for g in "mkc" for i in range(n))


def parameter_vector(pantograph: Pantograph) -> np.ndarray:
    """All parameters of ``pantograph`` in :func:`parameter_names` order."""
    return np.concatenate([pantograph.masses, pantograph.stiffness, pantograph.damping])


def with_parameters(pantograph: Pantograph, values, name: str | None = None) -> Pantograph:
    """A copy of ``pantograph`` with all parameters replaced (same static force and note).

    Parameters
    ----------
    pantograph : plant.Pantograph
        Template.
    values : array_like, shape (3N,)
        In :func:`parameter_names` order.
    name : str, optional
        New name; default the template's.

    Returns
    -------
    plant.Pantograph
    """
    v = np.asarray(values, float)
    n = pantograph.n
    return Pantograph(tuple(v[:n]), tuple(v[n:2 * n]), tuple(v[2 * n:]),
                      pantograph.static_force, name=name or pantograph.name,
                      note=pantograph.note)


@dataclass(frozen=True, eq=False)
class Calibration:
    """Result of :func:`identify`.

    Attributes
    ----------
    pantograph : plant.Pantograph
        Identified model.
    start : plant.Pantograph
        Start model.
    names : tuple of str
        Names of the estimated parameters (zero-start ones are held).
    log_cov : ndarray, shape (p, p)
        Covariance of the natural logs of the estimated parameters.
    fisher : ndarray, shape (p, p)
        Fisher information ``JᵀJ`` in log-parameters.
    chi2_red : float
        Reduced χ² of the whitened residuals (≈ 1 when model and noise fit).
    frf : calibration.frf.MeasuredFRF
        Measured spectra used.
    fitted : ndarray, shape (F, 2), complex
        Model responses at the identified parameters.
    sensor : plant.sensors.Accelerometer
        Data sheet whose anti-alias filter was modelled.
    load_cell : plant.rig.LoadCell or None
        Load cell whose filter was modelled.
    discard : int
        Periods dropped for the transient.
    nfev : int
        Residual evaluations of the optimiser.
    warnings : list of str
        Identifiability and fit warnings.
    """

    pantograph: Pantograph
    start: Pantograph
    names: tuple
    log_cov: np.ndarray
    fisher: np.ndarray
    chi2_red: float
    frf: MeasuredFRF
    fitted: np.ndarray
    sensor: Accelerometer
    load_cell: LoadCell | None
    discard: int
    nfev: int
    warnings: list = field(default_factory=list)

    @property
    def values(self) -> np.ndarray:
        """Identified values of :attr:`names`."""
        full = dict(zip(parameter_names(self.pantograph.n),
                        parameter_vector(self.pantograph), strict=True))
        return np.array([full[k] for k in self.names])

    @property
    def rel_std(self) -> np.ndarray:
        """Relative standard deviations of :attr:`names` (std of the logs)."""
        return np.sqrt(np.diag(self.log_cov))

    def interval(self, z: float = Z95) -> tuple[np.ndarray, np.ndarray]:
        """Intervals ``value · exp(±z σ_log)`` of :attr:`names` (default 95 %).

        Parameters
        ----------
        z : float
            Normal quantile (1.96 for 95 %).

        Returns
        -------
        (ndarray, ndarray)
            Lower and upper limits.
        """
        return self.values * np.exp(-z * self.rel_std), self.values * np.exp(z * self.rel_std)


def settle_periods(pantograph: Pantograph, period_s: float) -> int:
    """Leading periods to drop so the start model's transient decays by ``exp(-10)``.

    Parameters
    ----------
    pantograph : plant.Pantograph
        Start model.
    period_s : float
        Excitation period (s).

    Returns
    -------
    int
        At least 1.
    """
    rate = np.min(-np.linalg.eigvals(pantograph.matrices()[0]).real)
    return max(1, int(np.ceil(SETTLE_E_FOLDS / rate / period_s)))


class _Problem:
    """Whitened residuals of the errors-in-variables fit for log-parameters."""

    def __init__(self, frf: MeasuredFRF, start: Pantograph, free: np.ndarray,
                 filt: np.ndarray):
        self.frf, self.start, self.free, self.filt = frf, start, free, filt
        self.full = parameter_vector(start)

    def values(self, theta) -> np.ndarray:
        v = self.full.copy()
        v[self.free] = np.exp(theta)
        return v

    def model(self, theta) -> np.ndarray:
        n = self.start.n
        v = self.values(theta)
        return chain_frf(v[:n], v[n:2 * n], v[2 * n:], self.frf.f_hz) * self.filt[:, None]

    def __call__(self, theta) -> np.ndarray:
        h = self.model(theta)
        cov = self.frf.cov
        cyy, cyu, cuu = cov[:, 1:, 1:], cov[:, 1:, :1], cov[:, 0, 0].real
        hc = h[:, :, None]
        sig = (cyy - hc @ cyu.conj().transpose(0, 2, 1) - cyu @ hc.conj().transpose(0, 2, 1)
               + cuu[:, None, None] * (hc @ hc.conj().transpose(0, 2, 1)))
        e = self.frf.y - h * self.frf.u[:, None]
        chol = np.linalg.cholesky(sig)
        z = np.linalg.solve(chol, e[:, :, None])[:, :, 0]
        return np.sqrt(2.0) * np.concatenate([z.real.ravel(), z.imag.ravel()])

    def log_ratio(self, theta) -> np.ndarray:
        """``ln(H_model / H_measured)``: relative amplitude and phase errors (stage 1)."""
        r = np.log(self.model(theta) / self.frf.h)
        return np.concatenate([r.real.ravel(), r.imag.ravel()])

    def jacobian(self, theta) -> np.ndarray:
        cols = []
        for j in range(theta.size):
            step = np.zeros(theta.size)
            step[j] = JAC_STEP
            cols.append((self(theta + step) - self(theta - step)) / (2 * JAC_STEP))
        return np.stack(cols, 1)


def identify(record: RigRecord, start: Pantograph, sensor: Accelerometer,
             load_cell: LoadCell | None = None, period_s: float | None = None,
             discard: int | None = None, f_max_hz: float | None = None) -> Calibration:
    """Identify the chain's parameters from a periodic rig test (module docstring).

    Parameters
    ----------
    record : plant.rig.RigRecord
        Measured force and accelerations.
    start : plant.Pantograph
        Start values (and the static force and number of masses kept).
    sensor : plant.sensors.Accelerometer
        The accelerometers' data sheet (rate and anti-alias filter).
    load_cell : plant.rig.LoadCell, optional
        The load cell's data sheet; default the record's, else no filter.
    period_s : float, optional
        Excitation period; default the record's.
    discard : int, optional
        Leading periods dropped; default :func:`settle_periods` of ``start``,
        lengthened (and the fit repeated) if the identified model settles slower.
    f_max_hz : float, optional
        Highest line used (Hz).

    Returns
    -------
    Calibration

    Raises
    ------
    InputError
        Unknown period, rate mismatch, too short a record, no excitation.
    """
    period_s = period_s if period_s is not None else record.period_s
    if period_s is None:
        raise InputError("the rig record does not state its excitation period; give --period S")
    if abs(record.dt * sensor.rate_hz - 1.0) > 1e-3:
        raise InputError(f"sensor rate {sensor.rate_hz:g} Hz disagrees with the record's "
                         f"{1.0 / record.dt:.6g} Hz")
    load_cell = load_cell if load_cell is not None else record.load_cell
    auto = discard is None
    discard = settle_periods(start, period_s) if auto else int(discard)
    all_names = parameter_names(start.n)
    free = parameter_vector(start) > 0
    notes: list[str] = []
    for _ in range(2 * free.size):  # each pass drops a parameter or lengthens the discard
        frf = measured_frf(record.force, record.acc, record.dt, period_s, discard, f_max_hz)
        prob = _Problem(frf, start, free, filters(sensor, load_cell, frf.f_hz))
        res, fisher, log_cov, chi2_red = _fit(prob, np.log(parameter_vector(start)[free]))
        std = np.sqrt(np.clip(np.diag(log_cov), 0, None))
        lost = (std > MAX_REL_STD) & (chi2_red < CHI2_WARN)  # a misfit's information is moot
        if lost.any():
            j = int(np.flatnonzero(free)[np.argmax(np.where(lost, std, -1))])
            free[j] = False
            notes.append(f"{all_names[j]} cannot be identified by this test (relative std "
                         f"above {MAX_REL_STD:.0%} from the Fisher information): held at its "
                         f"start value {parameter_vector(start)[j]:.4g}, no uncertainty given")
            continue
        pan = with_parameters(start, prob.values(res.x), name=f"{start.name}-calibrated")
        if auto and settle_periods(pan, period_s) > discard:
            discard = settle_periods(pan, period_s)
            continue
        break
    names = tuple(n for n, f in zip(all_names, free, strict=True) if f)
    warnings = notes + _warnings(names, fisher, log_cov, chi2_red, res)
    if settle_periods(pan, period_s) > discard:
        warnings.append(f"the identified model settles more slowly than assumed: "
                        f"{settle_periods(pan, period_s)} periods should be discarded, "
                        f"{discard} were")
    return Calibration(pantograph=pan, start=start, names=names, log_cov=log_cov,
                       fisher=fisher, chi2_red=chi2_red, frf=frf, fitted=prob.model(res.x),
                       sensor=sensor, load_cell=load_cell, discard=discard,
                       nfev=int(res.nfev), warnings=warnings)


def _fit(prob: _Problem, theta0: np.ndarray):
    """Two-stage least squares; the Fisher information and covariance at the optimum.

    Stage 1 fits relative (log-ratio) errors within a factor
    :data:`START_FACTOR` of the start, which pulls resonances into place from
    far off; stage 2 is the weighted fit. Should it end in a misfit (a local
    minimum at a misplaced mode), up to :data:`RESTARTS` further starts, spread
    deterministically (seeded Latin-hypercube-like draws) over ±30 % of the
    start, are tried and the lowest cost kept.
    """
    best = None
    starts = [theta0] + list(theta0 + np.log1p(
        0.3 * np.random.default_rng(0).uniform(-1, 1, (RESTARTS, theta0.size))))
    for start in starts:
        lo, hi = theta0 - np.log(START_FACTOR), theta0 + np.log(START_FACTOR)
        x1 = least_squares(prob.log_ratio, start, method="trf", bounds=(lo, hi),
                           max_nfev=2000).x
        res = least_squares(prob, x1, method="lm", x_scale=1.0, xtol=1e-12, ftol=1e-12,
                            max_nfev=2000)
        if best is None or res.cost < best.cost:
            best = res
        if 2 * best.cost / (best.fun.size - theta0.size) < CHI2_WARN:
            break
    res = best
    jac = prob.jacobian(res.x)
    resid = prob(res.x)
    chi2_red = float(resid @ resid / (resid.size - res.x.size))
    fisher = jac.T @ jac
    return res, fisher, _inverse(fisher) * max(1.0, chi2_red), chi2_red


def _inverse(fisher: np.ndarray) -> np.ndarray:
    """Inverse of the information; a (nearly) null direction gets a huge variance, not 0.

    ``pinv`` would give a null direction zero variance, hiding exactly the
    parameters the test cannot see; eigenvalues are floored at 1e-14 of the
    largest instead, so their variance is large and they are flagged.
    """
    lam, vec = np.linalg.eigh(fisher)
    lam = np.maximum(lam, 1e-14 * max(lam.max(), 1e-300))
    return (vec / lam) @ vec.T


def _warnings(names, fisher, log_cov, chi2_red, res) -> list[str]:
    out = []
    if not res.success:
        out.append(f"the fit did not converge: {res.message}")
    if chi2_red > CHI2_WARN:
        out.append(f"reduced chi-square {chi2_red:.2f} > {CHI2_WARN:g}: the chain model does "
                   "not explain the measured responses within their noise (intervals widened "
                   "by it)")
    std = np.sqrt(np.diag(log_cov))
    flagged = std > POOR_REL_STD
    for name, s in zip(names, std, strict=True):
        if s > POOR_REL_STD:
            out.append(f"{name} is poorly identified by this test: relative std {s:.1%} "
                       f"(> {POOR_REL_STD:.0%}) from the Fisher information")
    lam, vec = np.linalg.eigh(fisher)
    for lam_i, v in zip(lam, vec.T, strict=True):
        s = 1.0 / np.sqrt(lam_i) if lam_i > 0 else np.inf
        single = np.abs(v).max() > 0.95 and flagged[np.argmax(np.abs(v))]
        if s > POOR_REL_STD and not single:  # a single flagged parameter is named above
            parts = [f"{v[j]:+.2f} ln {names[j]}" for j in np.argsort(-np.abs(v))[:3]
                     if abs(v[j]) > 0.2]
            out.append(f"the combination {' '.join(parts)} is not identifiable: std "
                       f"{s:.1%} along it (Fisher eigenvalue {lam_i:.3g})")
    return out
