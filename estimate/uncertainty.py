"""Model uncertainty in ``pantobench estimate``: the estimates over models drawn from it.

A pantograph TOML may carry ``[uncertainty]`` (:mod:`calibration.uncertainty`:
data-sheet tolerances, or the covariance written by ``pantobench
calibrate``). Then every estimator, already fitted and run on the nominal
model, is fitted again on each of ``--draws`` models drawn from it and run
over the same record; the same draws serve every estimator (common random
numbers, seed ``--draw-seed``), so differences between estimators are not
draw noise.

Re-fitting keeps each estimator's parameters as the nominal run used them,
and what an estimator tagged ``needs_training`` tuned on its training record
at the nominal fit is kept too (a parameter left ``None`` whose fitted value
``<name>_`` exists): ``luenberger-pso``'s PSO-chosen observer poles (its gains
are re-placed on each drawn model) and ``gplfm``'s force-prior
hyperparameters ``length_scale``, ``force_std``. Re-tuning per draw would cost
~80 s (the swarm) or ~30 s (the likelihood search) per model and would mix
tuning noise into the model's effect; designs derived from the model itself
(``uio``'s raised-damping poles, the Kalman gains) are re-derived on each.

Intervals: for each statistic of :func:`estimators.scoring.statistics` (mean,
σ, Fm ± 3σ, max, min) the nominal estimate ± ``t(0.975, M-1) · s``, with
``s`` the standard deviation over the ``M`` draws — a Student-t interval,
because ``s`` itself comes from few draws. The band over time is the same
interval per sample of the 20 Hz low-passed force. A statistic is *model
dominated* when this interval's half-width exceeds the spread of the same
statistic across the estimators on the nominal model: their agreement then
says nothing about the model error, which dominates.

Cost: ``M`` fits and chunked estimates per estimator; the per-sample band
holds ``M`` low-passed forces per estimator (8 bytes per sample each).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pantobench.plant.validate import InputError

#: Default number of drawn models: with every built-in estimator a 60 s
#: record stays under a minute (``benchmarks/bench_calibrate.py`` measures it).
DEFAULT_DRAWS = 10
#: Default seed of the draws.
DEFAULT_DRAW_SEED = 0
#: Statistics given intervals, as named by ``estimators.scoring.statistics``.
STATISTICS = ("mean", "std", "stat_max", "stat_min", "max", "min")


def load_uncertainty(name_or_path, pantograph):
    """The ``[uncertainty]`` of a pantograph TOML, or ``None`` (presets, no table).

    Parameters
    ----------
    name_or_path : str or Path
        What ``--pantograph`` was given.
    pantograph : plant.Pantograph
        The pantograph read from it.

    Returns
    -------
    calibration.ModelUncertainty or None
    """
    from pantobench.calibration import ModelUncertainty

    path = Path(name_or_path)
    if path.suffix.lower() != ".toml" or not path.is_file():
        return None
    with open(path, "rb") as fh:
        table = tomllib.load(fh)
    if "uncertainty" not in table:
        return None
    return ModelUncertainty.from_table(table["uncertainty"], pantograph, str(path))


def check_draws(count) -> int:
    """``--draws``: an integer >= 2 (a spread needs two models)."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise InputError(f"--draws must be an integer >= 2, got {count!r}")
    return count


@dataclass
class UncertainRun:
    """One estimator over the drawn models.

    Attributes
    ----------
    name : str
        Estimator.
    nominal : dict
        Statistics on the nominal model.
    draws : ndarray, shape (M, len(STATISTICS))
        Statistics on each drawn model.
    band_lo, band_hi : ndarray, shape (n,)
        Per-sample interval of the low-passed force (N).
    """

    name: str
    nominal: dict
    draws: np.ndarray
    band_lo: np.ndarray
    band_hi: np.ndarray

    def interval(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits for :data:`STATISTICS` (module docstring)."""
        from scipy.stats import t as student

        nom = np.array([self.nominal[k] for k in STATISTICS])
        half = student.ppf(0.975, self.draws.shape[0] - 1) * self.draws.std(axis=0, ddof=1)
        return nom - half, nom + half


def _estimator_for(run, model, job):
    """A fresh estimator with the nominal run's parameters (and tuned values), fitted on model."""
    from pantobench import estimators

    params = dict(run.params)
    fitted = getattr(run, "fitted", None)
    if run.tags["needs_training"] and fitted is not None:  # tuned on training: keep, not re-run
        for key, value in run.params.items():
            if value is None and hasattr(fitted, f"{key}_"):
                params[key] = getattr(fitted, f"{key}_")
    est = estimators.get(run.name)(**params)
    est.fit(model, job.dt, sensor=job.sensor)
    return est


def run_draws(job, runs, uncertainty, count: int, seed: int) -> list[UncertainRun]:
    """Every estimator of ``runs`` over ``count`` models drawn from ``uncertainty``.

    Parameters
    ----------
    job : pantobench.estimate.Job
        The validated command.
    runs : list of pantobench.estimate.EstimatorRun
        The nominal runs.
    uncertainty : calibration.ModelUncertainty
        Source of the models.
    count : int
        Number of models.
    seed : int
        Seed of the draws (the same models for every estimator).

    Returns
    -------
    list of UncertainRun
    """
    from pantobench.estimate import estimate_chunked
    from pantobench.estimators.scoring import lowpass, statistics

    models = uncertainty.draw(count, seed)
    out = []
    for run in runs:
        nominal = statistics(run.force, job.dt, window=job.window).as_dict()
        stats, bands = [], []
        online = run.tags["online"]
        overlap = int(round((job.overlap_s if online else job.offline_overlap_s) / job.dt))
        for model in models:
            est = _estimator_for(run, model, job)
            force, _ = estimate_chunked(est, job.recording.acc, job.prior_force,
                                        chunk=max(2, int(round(job.chunk_s / job.dt))),
                                        overlap=overlap, lookahead=0 if online else overlap)
            st = statistics(force, job.dt, window=job.window).as_dict()
            stats.append([st[k] for k in STATISTICS])
            bands.append(lowpass(force, job.dt))
        from scipy.stats import t as student

        bands = np.asarray(bands)
        half = student.ppf(0.975, count - 1) * bands.std(axis=0, ddof=1)
        centre = lowpass(run.force, job.dt)
        out.append(UncertainRun(run.name, nominal, np.asarray(stats), centre - half,
                                centre + half))
    return out


def table(uruns: list[UncertainRun]):
    """``uncertainty.csv``: per estimator and statistic the nominal value and interval.

    Parameters
    ----------
    uruns : list of UncertainRun
        The draws.

    Returns
    -------
    pandas.DataFrame
        Columns ``estimator``, ``statistic``, ``nominal_N``, ``lo95_N``,
        ``hi95_N``, ``draw_std_N``, ``spread_across_estimators_N``,
        ``dominated_by`` (``"model"`` or ``"estimators"``).
    """
    import pandas as pd

    nominal = np.array([[u.nominal[k] for k in STATISTICS] for u in uruns])
    spread = nominal.max(axis=0) - nominal.min(axis=0) if len(uruns) > 1 else \
        np.zeros(len(STATISTICS))
    rows = []
    for u, nom in zip(uruns, nominal, strict=True):
        lo, hi = u.interval()
        for j, key in enumerate(STATISTICS):
            rows.append({"estimator": u.name, "statistic": key, "nominal_N": nom[j],
                         "lo95_N": lo[j], "hi95_N": hi[j],
                         "draw_std_N": float(u.draws[:, j].std(ddof=1)),
                         "spread_across_estimators_N": spread[j],
                         "dominated_by": "model" if (hi[j] - lo[j]) / 2 > spread[j]
                         else "estimators"})
    return pd.DataFrame(rows)


def write(job, uruns, count: int, seed: int, source: str) -> list[Path]:
    """Write ``uncertainty.csv`` and ``uncertainty.html`` atomically into ``job.out``.

    Parameters
    ----------
    job : pantobench.estimate.Job
        The command (output folder).
    uruns : list of UncertainRun
        The draws.
    count, seed : int
        Draws and seed.
    source : str
        The pantograph TOML.

    Returns
    -------
    list of Path
    """
    from pantobench.plant.io import atomic_write
    from pantobench.reporting.uncertainty_page import render_page

    frame = table(uruns)
    page = render_page(job, uruns, frame, count, seed, source)
    return [atomic_write(job.out / "uncertainty.csv", lambda fh: frame.to_csv(fh, index=False),
                         mode="w"),
            atomic_write(job.out / "uncertainty.html", lambda fh: fh.write(page), mode="w")]
