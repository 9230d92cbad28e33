"""The self-contained HTML report of ``pantobench estimate`` (:func:`render_report`).

With no true force, the estimators' disagreement is the user's evidence: the
page shows every estimate over time and as a histogram, the pairwise dynamic
RMS differences and correlations (:func:`disagreement`), the spread across
estimators over time (:func:`across`) and what produced the page. Long
records are drawn as per-bin statistics, not decimated lines.

The page sits below the command in the layers (the command calls it, never the
reverse), so it takes the command's objects by what they hold, not by type:
a *job* with ``recording`` (``t``), ``pantograph``, ``sensor``, ``dt``,
``window`` and the provenance fields of :class:`pantobench.estimate.Job`, and
*runs* with ``name``, ``force``, ``variance``, ``tags``, ``params`` and timings
as in :class:`pantobench.estimate.EstimatorRun`.
"""

from __future__ import annotations

import numpy as np

from pantobench.reporting.render import data_uri, environment, figure, plain_text, styled_table

#: Records up to this many samples are drawn sample by sample; longer ones as
#: statistics over bins (a line of millions of points only shows ink).
RAW_POINTS = 20_000
#: Most bins of a binned whole-record figure; bins are at least 1 s long.
PLOT_BINS = 2000
#: Length of the full-resolution zoom at the window's start (s).
ZOOM_S = 5.0
_DPI = 100


def _figure(rows: int = 1, cols: int = 1, size=(9.0, 3.2)):
    return figure(size[0], size[1], rows, cols, layout="tight")


def filtered_forces(runs: list, dt: float) -> np.ndarray:
    """The estimates after the 20 Hz zero-phase low-pass, one column each, shape (n, k)."""
    from pantobench.estimators.scoring import lowpass

    out = np.empty((runs[0].force.size, len(runs)))
    for j, r in enumerate(runs):  # column by column: the filter's copies stay 1-D
        out[:, j] = lowpass(r.force, dt)
    return out


def _centred(filtered: np.ndarray, window: np.ndarray, j: int) -> np.ndarray:
    x = filtered[window, j]  # a copy
    x -= x.mean()
    return x


def disagreement(filtered: np.ndarray, window: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairwise dynamic RMS differences (N, means removed) and correlations over the window.

    With no truth, how far the estimators are apart is the evidence: two
    methods built on different assumptions that agree to a few N are more
    credible than one alone. Computed pair by pair on 1-D copies, so a long
    record never needs a second ``(n, k)`` array.

    Parameters
    ----------
    filtered : ndarray, shape (n, k)
        Low-passed estimates, one column each (:func:`filtered_forces`).
    window : ndarray of bool, shape (n,)
        Samples compared.

    Returns
    -------
    rms, corr : ndarray, shape (k, k)
        Dynamic RMS difference (N) and Pearson correlation of each pair.
    """
    k = filtered.shape[1]
    sd = np.array([_centred(filtered, window, j).std() for j in range(k)])
    rms = np.zeros((k, k))
    corr = np.diag(np.where(sd > 0, 1.0, np.nan))
    for i in range(k):
        xi = _centred(filtered, window, i)
        for j in range(i + 1, k):
            d = _centred(filtered, window, j)
            with np.errstate(invalid="ignore", divide="ignore"):
                corr[i, j] = corr[j, i] = np.dot(xi, d) / d.size / (sd[i] * sd[j])
            d -= xi
            rms[i, j] = rms[j, i] = float(np.sqrt(np.dot(d, d) / d.size))
    return rms, corr


def across(filtered: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum, maximum and standard deviation across estimators at each instant.

    Accumulated column by column (1-D temporaries only); the σ is the
    population one, ``sqrt(mean(x²) - mean(x)²)``, clipped at 0.

    Parameters
    ----------
    filtered : ndarray, shape (n, k)
        Low-passed estimates, one column each.

    Returns
    -------
    lo, hi, sd : ndarray, shape (n,)
    """
    lo, hi = filtered[:, 0].copy(), filtered[:, 0].copy()
    s1, s2 = filtered[:, 0].copy(), filtered[:, 0] ** 2
    for j in range(1, filtered.shape[1]):
        c = filtered[:, j]
        np.minimum(lo, c, out=lo)
        np.maximum(hi, c, out=hi)
        s1 += c
        s2 += c * c
    k = filtered.shape[1]
    s1 /= k
    s2 /= k
    s2 -= s1 * s1
    return lo, hi, np.sqrt(np.maximum(s2, 0.0, out=s2), out=s2)


def _bins(t: np.ndarray, x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Bin centres, ``x`` cut into bins (axis 1) and the bin length (s); the tail is dropped."""
    m = max(int(round(1.0 / dt)), int(np.ceil(t.size / PLOT_BINS)))
    nb = t.size // m
    return t[: nb * m].reshape(nb, m).mean(axis=1), x[: nb * m].reshape(nb, m, -1), m * dt


@plain_text
def _fig_series(t, filtered, names, window, dt) -> str:
    fig, ax = _figure(2, 1, (9.0, 6.0))
    zoom = window & (t <= t[window][0] + ZOOM_S)
    if t.size <= RAW_POINTS:
        for j, name in enumerate(names):
            ax[0, 0].plot(t, filtered[:, j], lw=0.7, label=name)
        ax[0, 0].set_title("whole record")
        ax[0, 0].set_ylabel("P, 20 Hz low-pass (N)")
    else:
        tb, xb, width = _bins(t, filtered, dt)
        for j, name in enumerate(names):
            ax[0, 0].plot(tb, xb[:, :, j].std(axis=1), lw=0.8, label=name)
        ax[0, 0].set_title(f"whole record: σ of each estimate in {width:g} s bins")
        ax[0, 0].set_ylabel("σ in bin (N)")
    for j, name in enumerate(names):
        ax[1, 0].plot(t[zoom], filtered[zoom, j], lw=0.9, label=name)
    ax[1, 0].set_title(f"first {ZOOM_S:g} s of the statistics window, every sample")
    ax[1, 0].set_ylabel("P, 20 Hz low-pass (N)")
    for a in ax[:, 0]:
        a.set_xlabel("t (s)")
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8, ncol=min(4, len(names)))
    return data_uri(fig, dpi=_DPI)


@plain_text
def _fig_histograms(filtered, names, window) -> str:
    fig, ax = _figure(size=(9.0, 3.2))
    lo = min(filtered[window, j].min() for j in range(len(names)))
    hi = max(filtered[window, j].max() for j in range(len(names)))
    edges = np.linspace(lo, hi, 61) if hi > lo else 60
    for j, name in enumerate(names):
        ax[0, 0].hist(filtered[window, j], bins=edges, density=True, histtype="step", lw=1.2,
                      label=name)
    ax[0, 0].set_xlabel("P, 20 Hz low-pass (N)")
    ax[0, 0].set_ylabel("density (1/N)")
    ax[0, 0].legend(fontsize=8)
    ax[0, 0].grid(alpha=0.3)
    return data_uri(fig, dpi=_DPI)


@plain_text
def _fig_matrices(rms, corr, names) -> str | None:
    if len(names) < 2:
        return None
    import seaborn as sns

    fig, ax = _figure(1, 2, (11.0, 4.4))
    sns.heatmap(rms, annot=True, fmt=".2f", xticklabels=names, yticklabels=names,
                cmap="rocket_r", ax=ax[0, 0], cbar_kws={"label": "N"})
    ax[0, 0].set_title("dynamic RMS difference (N)")
    sns.heatmap(corr, annot=True, fmt=".3f", xticklabels=names, yticklabels=names,
                cmap="vlag", vmin=-1, vmax=1, ax=ax[0, 1])
    ax[0, 1].set_title("correlation")
    return data_uri(fig, dpi=_DPI)


@plain_text
def _fig_spread(t, filtered, names, dt) -> str | None:
    if len(names) < 2:
        return None
    fig, ax = _figure(2, 1, (9.0, 5.0))
    lo, hi, spread = across(filtered)
    if t.size <= RAW_POINTS:
        ax[0, 0].fill_between(t, lo, hi, alpha=0.35, label="min–max")
        ax[0, 0].plot(t, np.median(filtered, axis=1), lw=0.8, color="k", label="median")
        ax[0, 0].set_ylabel("P (N)")
        ax[1, 0].plot(t, spread, lw=0.8)
        ax[1, 0].set_ylabel("σ across estimators (N)")
    else:
        hi -= lo  # the range, in place
        tb, rng, width = _bins(t, hi[:, None], dt)
        ax[0, 0].plot(tb, rng[:, :, 0].max(axis=1), lw=0.8, label="largest in bin")
        ax[0, 0].plot(tb, np.median(rng[:, :, 0], axis=1), lw=0.8, label="median in bin")
        ax[0, 0].set_ylabel(f"max - min across (N), {width:g} s bins")
        _, sb, _ = _bins(t, spread[:, None], dt)
        ax[1, 0].plot(tb, np.sqrt(np.mean(sb[:, :, 0] ** 2, axis=1)), lw=0.8)
        ax[1, 0].set_ylabel("RMS of σ across (N)")
    ax[0, 0].legend(fontsize=8)
    for a in ax[:, 0]:
        a.set_xlabel("t (s)")
        a.grid(alpha=0.3)
    return data_uri(fig, dpi=_DPI)


def _matrix_table(values, names, uuid: str, digits: int):
    import pandas as pd

    return styled_table(pd.DataFrame(values, index=names, columns=names), uuid, digits,
                        index=True)


def _estimator_rows(runs: list) -> list[dict]:
    return [{"name": r.name, "source": r.source,
             "kind": "online" if r.tags["online"] else "offline (smoother)",
             "uses_sensor": r.tags["uses_sensor"], "reference": r.tags["reference"],
             "params": ", ".join(f"{k}={v!r}" for k, v in r.params.items()),
             "fit_s": f"{r.fit_s:.2f}", "estimate_s": f"{r.estimate_s:.2f}"} for r in runs]


def _inputs(job) -> dict:
    rec, pan = job.recording, job.pantograph
    sensor = job.sensor
    return {
        "recording": rec.path, "samples": rec.n, "rate_hz": f"{rec.rate_hz:g}",
        "duration_s": f"{rec.n * rec.dt:g}", "units": rec.units,
        "columns": ", ".join(f"{k} = {v}" for k, v in rec.columns.items() if v is not None),
        "guessed": ", ".join(rec.guessed) or "none (all given)",
        "filled": rec.filled or ["nothing"],
        "pantograph": f"{pan.name} ({job.pantograph_source})",
        "masses": pan.masses, "stiffness": pan.stiffness, "damping": pan.damping,
        "static_force": pan.static_force,
        "sensor": ("none: the estimators assume an ideal sampler" if sensor is None else
                   f"{job.sensor_source}: {sensor.rate_hz:g} Hz, anti-alias "
                   + (f"Butterworth order {sensor.aa_order} at {sensor.cutoff_hz:g} Hz"
                      if sensor.aa_order else "none")
                   + f", noise {sensor.noise_rms} m/s², quantisation {sensor.quantisation}"),
        "prior": f"{job.prior_force:.2f} N ({job.prior_source})",
        "window": f"{job.window_s[0]:g} to {job.window_s[1]:g} s",
        "chunks": f"{job.chunk_s:g} s; warm-up {job.overlap_s:g} s (online), "
                  f"{job.offline_overlap_s:g} s before and after (offline)",
    }


def render_report(job, runs: list, stats, versions: dict) -> str:
    """The self-contained ``index.html``: tables, base64 figures, what produced them.

    Parameters
    ----------
    job : Job
        The validated inputs.
    runs : list of EstimatorRun
        One per estimator.
    stats : pandas.DataFrame
        :func:`statistics_table`.
    versions : dict
        :func:`versions`.

    Returns
    -------
    str
        HTML with no external reference (figures are ``data:`` URIs, CSS inline).
    """
    names = [r.name for r in runs]
    t = job.recording.t
    filtered = filtered_forces(runs, job.dt)
    rms, corr = disagreement(filtered, job.window)
    keep = [c for c in stats.columns if c != "prior_force_N"]
    return environment().get_template("estimate.html.j2").render(
        inputs=_inputs(job), notes=job.notes, estimators=_estimator_rows(runs),
        statistics=styled_table(stats[keep], "stats"), versions=versions,
        rms_table=_matrix_table(rms, names, "rms", 2) if len(names) > 1 else None,
        corr_table=_matrix_table(corr, names, "corr", 3) if len(names) > 1 else None,
        fig_series=_fig_series(t, filtered, names, job.window, job.dt),
        fig_hist=_fig_histograms(filtered, names, job.window),
        fig_matrices=_fig_matrices(rms, corr, names),
        fig_spread=_fig_spread(t, filtered, names, job.dt))
