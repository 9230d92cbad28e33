"""The self-contained HTML report of ``pantobench estimate`` (:func:`render_report`).

The first screen answers what a user acts on: which estimate to report (the
study's evidence at the record's speed, and any estimator further from the
others than the study's errors allow), whether it passes EN 50367 (each
criterion with its margin) and whether the input is sane (clipping, dead
channels, filled samples, removed means). Below it, with no true force, the
estimators' disagreement is the evidence: the accelerations over time, the
Welch spectra of the accelerations and of every estimate with the 20 Hz
evaluation band, every estimate over time (statistics window and settling
periods shaded, variance bands, loss-of-contact instants) and as a histogram,
the pairwise dynamic RMS differences and correlations (:func:`disagreement`),
the spread across estimators over time (:func:`across`) and what produced the
page. Long records are drawn as per-bin statistics, not decimated lines.

Settling period: the time from switch-on until an estimator's own variance
is within 10 % of its smallest value over the record
(:func:`pantobench.estimators.scoring.variance_settled_time` with the whole
record as its window); an estimator without a variance has no settling period
that can be measured without the true force, and the page says so.

The page sits below the command in the layers (the command calls it, never the
reverse), so it takes the command's objects by what they hold, not by type:
a *job* with ``recording`` (``t``, ``acc``, ``filled_mask``), ``pantograph``,
``sensor``, ``dt``, ``window``, ``recommendation``, ``limits``,
``input_warnings``, ``uncertainty`` and the provenance fields of
:class:`pantobench.estimate.Job`, and
*runs* with ``name``, ``force``, ``variance``, ``tags``, ``params`` and timings
as in :class:`pantobench.estimate.EstimatorRun`.
"""

from __future__ import annotations

import numpy as np

from pantobench.reporting.render import data_uri, environment, figure, plain_text, styled_table
from pantobench.studies.verdict import interval_text

#: Records up to this many samples are drawn sample by sample; longer ones as
#: statistics over bins (a line of millions of points only shows ink).
RAW_POINTS = 20_000
#: Most bins of a binned whole-record figure; bins are at least 1 s long.
PLOT_BINS = 2000
#: Length of the full-resolution zoom at the window's start (s).
ZOOM_S = 5.0
#: Welch segment length (s): 0.5 Hz resolution, several segments in a few seconds.
WELCH_SEGMENT_S = 2.0
#: The EN 50317/50367 evaluation band's upper edge (Hz), marked on the spectra.
BAND_HZ = 20.0
#: Two-sided 95 % Gaussian band of the variance bands (as the coverage score).
BAND_Z = 1.96
_DPI = 100


def _figure(rows: int = 1, cols: int = 1, size=(9.0, 3.2), **subplots):
    return figure(size[0], size[1], rows, cols, layout="tight", **subplots)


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


def settling_times(runs: list, dt: float) -> dict:
    """Each estimator's settling period (s from switch-on), None without a variance.

    Parameters
    ----------
    runs : list
        The estimator runs (``name``, ``variance``).
    dt : float
        Sample time (s).

    Returns
    -------
    dict
        Name -> :func:`pantobench.estimators.scoring.variance_settled_time`
        over the whole record, or None.
    """
    from pantobench.estimators.scoring import variance_settled_time

    out = {}
    for r in runs:
        var = r.variance
        ok = var is not None and np.all(np.isfinite(var))
        out[r.name] = variance_settled_time(var, dt) if ok else None
    return out


def _shade(ax, t, window, settle: dict, colours: dict) -> None:
    """The statistics window (grey) and each settling period (the estimator's colour)."""
    tw = t[window]
    ax.axvspan(tw[0], tw[-1], color="0.85", alpha=0.5, lw=0, zorder=0)
    for name, ts in settle.items():
        if ts:
            ax.axvspan(t[0], t[0] + ts, color=colours[name], alpha=0.12, lw=0, zorder=0)


def _contact_losses(ax, t, runs, colours, dt: float | None = None) -> None:
    """Tick marks at the foot of ``ax`` where an unfiltered estimate is <= 0 N.

    With ``dt`` (long records, binned figures) one tick per bin holding a loss.
    """
    lo = ax.get_ylim()[0]
    for r in runs:
        lost = r.force <= 0
        if not lost.any():
            continue
        tt = t[lost]
        if dt is not None:
            tb, lb, _ = _bins(t, lost[:, None], dt)
            tt = tb[lb[:, :, 0].any(axis=1)]
        ax.plot(tt, np.full(tt.size, lo), "|", ms=8, color=colours[r.name],
                label=f"{r.name}: P <= 0 (loss of contact)")


@plain_text
def _fig_series(t, filtered, runs, window, dt, settle) -> str:
    names = [r.name for r in runs]
    fig, ax = _figure(2, 1, (9.0, 6.0))
    colours = {n: f"C{j % 10}" for j, n in enumerate(names)}
    zoom = window & (t <= t[window][0] + ZOOM_S)
    if t.size <= RAW_POINTS:
        for j, name in enumerate(names):
            ax[0, 0].plot(t, filtered[:, j], lw=0.7, label=name, color=colours[name])
        ax[0, 0].set_title("whole record (grey: statistics window; tint: settling)")
        ax[0, 0].set_ylabel("P, 20 Hz low-pass (N)")
        _contact_losses(ax[0, 0], t, runs, colours)
    else:
        tb, xb, width = _bins(t, filtered, dt)
        for j, name in enumerate(names):
            ax[0, 0].plot(tb, xb[:, :, j].std(axis=1), lw=0.8, label=name, color=colours[name])
        ax[0, 0].set_title(f"whole record: σ of each estimate in {width:g} s bins")
        ax[0, 0].set_ylabel("σ in bin (N)")
        _contact_losses(ax[0, 0], t, runs, colours, dt)
    _shade(ax[0, 0], t, window, settle, colours)
    for j, r in enumerate(runs):
        ax[1, 0].plot(t[zoom], filtered[zoom, j], lw=0.9, label=r.name, color=colours[r.name])
        if r.variance is not None:
            half = BAND_Z * np.sqrt(np.maximum(r.variance[zoom], 0.0))
            ax[1, 0].fill_between(t[zoom], filtered[zoom, j] - half, filtered[zoom, j] + half,
                                  color=colours[r.name], alpha=0.15, lw=0)
    ax[1, 0].set_title(f"first {ZOOM_S:g} s of the statistics window, every sample "
                       f"(bands: ±{BAND_Z:g} √var)")
    ax[1, 0].set_ylabel("P, 20 Hz low-pass (N)")
    _contact_losses(ax[1, 0], t[zoom], [_Sliced(r, zoom) for r in runs], colours)
    for a in ax[:, 0]:
        a.set_xlabel("t (s)")
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8, ncol=min(4, len(names)))
    return data_uri(fig, dpi=_DPI)


class _Sliced:
    """A run's name and force on a slice (for :func:`_contact_losses`)."""

    def __init__(self, run, sl):
        self.name, self.force = run.name, run.force[sl]


def _envelope(ax, t, x, dt, colour, label) -> None:
    """``x`` over ``t``: every sample, or its per-bin range for long records."""
    if t.size <= RAW_POINTS:
        ax.plot(t, x, lw=0.6, color=colour, label=label)
        return
    tb, xb, _ = _bins(t, x[:, None], dt)
    ax.fill_between(tb, xb[:, :, 0].min(axis=1), xb[:, :, 0].max(axis=1), color=colour,
                    alpha=0.6, lw=0, label=f"{label} (range per bin)")


@plain_text
def _fig_inputs(t, acc, filled, window, dt, warnings) -> str:
    fig, ax = _figure(2, 1, (9.0, 4.6), sharex=True)
    for j, role in enumerate(("frame", "head")):
        a = ax[j, 0]
        _envelope(a, t, acc[:, j], dt, f"C{j}", f"{role} acceleration")
        tw = t[window]
        a.axvspan(tw[0], tw[-1], color="0.85", alpha=0.5, lw=0, zorder=0)
        if filled is not None and filled.any():
            a.plot(t[filled], acc[filled, j], "o", ms=3, color="red",
                   label=f"filled ({int(filled.sum())} samples)")
        if any(f"the {role} channel holds" in w for w in warnings):
            for v in (acc[:, j].max(), acc[:, j].min()):
                a.axhline(v, ls="--", lw=0.8, color="red")
        a.set_ylabel(f"{role} (m/s²)")
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    ax[0, 0].set_title("accelerations as the estimators got them (grey: statistics window)")
    ax[1, 0].set_xlabel("t (s)")
    return data_uri(fig, dpi=_DPI)


def spectra(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Welch power spectral density of each column of ``x`` (means removed).

    Parameters
    ----------
    x : ndarray, shape (n, k)
        Signals on the statistics window.
    dt : float
        Sample time (s).

    Returns
    -------
    f, psd : ndarray, shape (m,), (m, k)
        Frequencies (Hz) and one-sided PSD (unit² / Hz), Hann segments of
        :data:`WELCH_SEGMENT_S` (the whole signal if shorter), half overlap
        (``scipy.signal.welch`` defaults).
    """
    from scipy.signal import welch

    nper = int(min(x.shape[0], round(WELCH_SEGMENT_S / dt)))
    f, psd = welch(x, fs=1.0 / dt, nperseg=nper, detrend="constant", axis=0)
    return f, psd


@plain_text
def _fig_spectra(acc, runs, window, dt) -> str:
    from matplotlib.ticker import FuncFormatter

    fig, ax = _figure(1, 2, (11.0, 3.8))
    f, pa = spectra(acc[window], dt)
    top = min(0.5 / dt, 5 * BAND_HZ)
    shown = (f > 0) & (f <= top)  # no 0 Hz bin (means removed), nothing off the axis
    for j, role in enumerate(("frame", "head")):
        ax[0, 0].semilogy(f[shown], pa[shown, j], lw=0.8, label=role)
    for r in runs:  # one estimate at a time: no second (n, k) array for long records
        _, pf = spectra(r.force[window][:, None], dt)
        ax[0, 1].semilogy(f[shown], pf[shown, 0], lw=0.8, label=r.name)
    ax[0, 0].set_ylabel("PSD ((m/s²)²/Hz)")
    ax[0, 1].set_ylabel("PSD (N²/Hz)")
    ax[0, 0].set_title("accelerations")
    ax[0, 1].set_title("estimated forces (unfiltered)")
    for a in ax[0]:
        a.axvspan(0, BAND_HZ, color="C2", alpha=0.1, lw=0, label=f"0–{BAND_HZ:g} Hz band")
        a.axvline(BAND_HZ, color="C2", lw=0.8)
        a.set_xlim(0, top)
        a.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.0e}"))  # no mathtext
        a.set_xlabel("f (Hz)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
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


#: Columns of the EN 50317 statistics table (the rest of statistics.csv has its own tables).
_EN50317_COLUMNS = ("estimator", "mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
                    "kurtosis", "loss_of_contact_pct", "window_start_s", "window_stop_s")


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
                   + f", noise {sensor.noise_rms} m/s², quantisation {sensor.quantisation}"
                   + (f", AC coupling order {sensor.ac_order} at {sensor.ac_corner_hz:g} Hz"
                      if sensor.ac_order else "")
                   + f", zero-g offset {sensor.zero_g_offset:g} m/s²"),
        "prior": f"{job.prior_force:.2f} N ({job.prior_source})",
        "window": f"{job.window_s[0]:g} to {job.window_s[1]:g} s",
        "chunks": f"{job.chunk_s:g} s; warm-up {job.overlap_s:g} s (online), "
                  f"{job.offline_overlap_s:g} s before and after (offline)",
    }


#: The EN 50367 criteria as the page names them: key, label, statistic column.
CRITERIA = (("fm", "mean Fm", "mean_N"), ("sigma", "σ ≤ 0.3 Fm", "std_N"),
            ("stat_min", "Fm − 3σ > 0", "stat_min_N"), ("fmax", "maximum", "max_N"))


def _which(job, stats) -> dict:
    """The first screen's "which estimate": the study's picks, flags, the least favoured."""
    rec = job.recommendation
    if rec is None:
        return {"available": False}
    names = list(stats["estimator"])
    picks = []
    for role, p in rec.picks.items():
        head = p.best + (f" (tied with {', '.join(p.tied)})" if p.tied else "")
        picks.append({"role": role, "head": head, "ran": p.best in names, "tied": bool(p.tied),
                      "interval": f"p95 dynamic NRMSE {p.value:.3f} (95 % CI "
                                  f"{interval_text(p.ci_low, p.ci_high)}, {p.n_draws} draws)",
                      "sentence": p.sentence})
    flagged = stats[stats["consensus_flag"].astype(bool)]
    flags = [f"{r.estimator}: {r.consensus_rms_N:.2f} N from the median of the others, above "
             f"the {r.consensus_bound_N:.2f} N the study's errors allow" for r in
             flagged.itertuples()]
    known = stats[np.isfinite(stats["study_p95"].astype(float))]
    worst = None
    if len(known) > 1:  # of the estimators run: the cell may hold others not run here
        w = known.loc[known["study_p95"].astype(float).idxmax()]
        worst = f"{w['estimator']} (p95 {w['study_p95']:.3f}"
        if np.isfinite(float(w["consensus_bound_N"])):  # the consensus check ran on it
            worst += (f"; {w['consensus_rms_N']:.2f} N from the others, bound "
                      f"{w['consensus_bound_N']:.2f} N")
        worst += ")"
    checked = int(np.isfinite(stats["consensus_bound_N"].astype(float)).sum())
    notes = [str(n) for n in stats.get("consensus_note", []) if str(n).startswith("not checked")]
    return {"available": True, "picks": picks, "flags": flags, "worst": worst,
            "checked": checked, "not_checked": notes[0] if notes else "",
            # union bound over the per-estimator p95 (pantobench.estimate.recommend)
            "level": f"{min(100, 5 * checked)} %", "reason": rec.cell.reason,
            "source": rec.evidence.source, "shipped": rec.evidence.shipped,
            "no_sensor": job.sensor is None and rec.evidence.shipped}


def _criteria(row, lim) -> list[dict]:
    out = []
    for key, label, col in CRITERIA:
        limit = (f"{lim.fm_low:g} < Fm < {lim.fm_high:.1f} N" if key == "fm" else
                 f"{row[f'en50367_{key}_limit_N']:.1f} N")
        out.append({"label": label, "value": f"{row[col]:.1f} N", "limit": limit,
                    "margin": f"{row[f'en50367_{key}_margin_N']:+.1f} N",
                    "ok": bool(row[f"en50367_{key}_pass"])})
    return out


def _acceptance(job, stats) -> dict:
    """The first screen's "does it pass EN 50367": the recommended estimates, by criterion."""
    lim = job.limits
    if lim is None:
        return {"available": False}
    rows = stats.to_dict("records")
    chosen = [r for r in rows if r.get("recommended")] or rows
    return {"available": True, "label": lim.label,
            "estimates": [{"name": r["estimator"], "role": r.get("recommended", ""),
                           "ok": bool(r["en50367_pass"]), "criteria": _criteria(r, lim)}
                          for r in chosen],
            "passing": int(stats["en50367_pass"].astype(bool).sum()), "total": len(rows),
            "prior": f"{job.prior_force:.2f} N ({job.prior_source})"}


def _input_state(job) -> dict:
    """The first screen's "is the input sane": warnings, fills, means."""
    rec = job.recording
    filled = 0 if rec.filled_mask is None else int(np.count_nonzero(rec.filled_mask))
    means = [n for n in job.notes if "channel means kept" in n or "removed each channel" in n]
    return {"ok": not job.input_warnings, "warnings": job.input_warnings,
            "filled": (f"{filled} samples filled in {len(rec.fill_runs)} "
                       f"run{'' if len(rec.fill_runs) == 1 else 's'} (red dots below)"
                       if filled else "no samples filled"),
            "means": means[0].removeprefix("note: ") if means else "",
            "sensor": job.sensor is not None}


def _acceptance_table(stats):
    cols = ["estimator"] + [c for c in stats.columns if c.startswith("en50367_")]
    return styled_table(stats[cols], "accept", 1)


def _consensus_table(stats):
    cols = ["estimator", "study_role", "recommended", "study_p95", "consensus_rms_N",
            "consensus_bound_N", "consensus_flag"]
    return styled_table(stats[cols], "consensus", 3)


def render_report(job, runs: list, stats, versions: dict, filtered=None) -> str:
    """The self-contained ``index.html``: tables, base64 figures, what produced them.

    Parameters
    ----------
    job : Job
        The validated inputs.
    runs : list of EstimatorRun
        One per estimator.
    stats : pandas.DataFrame
        :func:`pantobench.estimate.statistics_table` (with its recommendation
        and EN 50367 columns when the job has them).
    versions : dict
        :func:`pantobench.estimate.versions`.
    filtered : ndarray, shape (n, k), optional
        The 20 Hz low-passed estimates (:func:`filtered_forces`; computed
        when not given).

    Returns
    -------
    str
        HTML with no external reference (figures are ``data:`` URIs, CSS inline).
    """
    names = [r.name for r in runs]
    rec = job.recording
    t = rec.t
    if filtered is None:
        filtered = filtered_forces(runs, job.dt)
    rms, corr = disagreement(filtered, job.window)
    keep = [c for c in stats.columns if c in _EN50317_COLUMNS]
    settle = settling_times(runs, job.dt)
    has_rec = job.recommendation is not None
    return environment().get_template("estimate.html.j2").render(
        inputs=_inputs(job), notes=job.notes, estimators=_estimator_rows(runs),
        which=_which(job, stats), acceptance=_acceptance(job, stats), input=_input_state(job),
        uncertainty_page="uncertainty.html" if job.uncertainty is not None else None,
        settling=[{"name": n, "text": "no variance: not measurable without the true force"
                   if v is None else f"{v:.2f} s"} for n, v in settle.items()],
        acceptance_table=_acceptance_table(stats) if job.limits is not None else None,
        consensus_table=_consensus_table(stats) if has_rec else None,
        fig_inputs=_fig_inputs(t, rec.acc, rec.filled_mask, job.window, job.dt,
                               job.input_warnings),
        fig_spectra=_fig_spectra(rec.acc, runs, job.window, job.dt),
        statistics=styled_table(stats[keep], "stats"), versions=versions,
        rms_table=_matrix_table(rms, names, "rms", 2) if len(names) > 1 else None,
        corr_table=_matrix_table(corr, names, "corr", 3) if len(names) > 1 else None,
        fig_series=_fig_series(t, filtered, runs, job.window, job.dt, settle),
        fig_hist=_fig_histograms(filtered, names, job.window),
        fig_matrices=_fig_matrices(rms, corr, names),
        fig_spread=_fig_spread(t, filtered, names, job.dt))
