"""The self-contained HTML page of ``pantobench calibrate`` (:func:`render_page`).

Shows what the identification rests on, so a reader can judge it: measured
and fitted frequency responses (magnitude and phase, with the measured ±2σ
band), the whitened residuals (unit variance if model and noise description
hold), the parameter table with start value, identified value, relative
standard deviation and 95 % interval, and every warning — parameters the
Fisher information says the test cannot identify first.
"""

from __future__ import annotations

import base64
import html
import io

import numpy as np

from pantobench.calibration.identify import Z95, Calibration, parameter_names, parameter_vector

_UNITS = {"m": "kg", "k": "N/m", "c": "N s/m"}


def png_uri(fig) -> str:
    """A matplotlib Figure as a ``data:image/png;base64`` URI (no timestamp: reproducible)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None}, bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _figures(cal: Calibration) -> list[str]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    f, h, fit, sd = cal.frf.f_hz, cal.frf.h, cal.fitted, cal.frf.h_std
    fig = Figure(figsize=(9.0, 6.0))
    FigureCanvasAgg(fig)
    ax = fig.subplots(2, 2, squeeze=False, sharex=True)
    for c, label in enumerate(("frame-side mass", "head")):
        a = ax[0, c]
        a.fill_between(f, np.abs(h[:, c]) - 2 * sd[:, c], np.abs(h[:, c]) + 2 * sd[:, c],
                       color="0.8", label="measured ±2σ")
        a.loglog(f, np.abs(h[:, c]), ".", ms=3, label="measured")
        a.loglog(f, np.abs(fit[:, c]), "-", lw=1, label="fitted")
        a.set_title(f"acceleration / force, {label}")
        a.set_ylabel("|H| (m/s² per N)")
        a.legend(fontsize=7)
        b = ax[1, c]
        b.semilogx(f, np.degrees(np.angle(h[:, c])), ".", ms=3)
        b.semilogx(f, np.degrees(np.angle(fit[:, c])), "-", lw=1)
        b.set_ylabel("phase (°)")
        b.set_xlabel("frequency (Hz)")
    out = [png_uri(fig)]
    fig = Figure(figsize=(9.0, 2.8))
    FigureCanvasAgg(fig)
    ax = fig.subplots(1, 2, squeeze=False)
    resid = (h - fit) / np.where(sd > 0, sd, np.inf)
    for c, label in enumerate(("frame-side mass", "head")):
        a = ax[0, c]
        a.semilogx(f, resid[:, c].real, ".", ms=3, label="real")
        a.semilogx(f, resid[:, c].imag, ".", ms=3, label="imaginary")
        a.axhline(2, color="0.6", lw=0.8)
        a.axhline(-2, color="0.6", lw=0.8)
        a.set_title(f"(measured - fitted) / σ, {label}")
        a.set_xlabel("frequency (Hz)")
        a.legend(fontsize=7)
    out.append(png_uri(fig))
    return out


def parameter_rows(cal: Calibration) -> list[dict]:
    """One row per chain parameter: start, identified, std, 95 % interval, status.

    Parameters
    ----------
    cal : Calibration
        The result.

    Returns
    -------
    list of dict
    """
    lo, hi = cal.interval(Z95)
    est = dict(zip(cal.names, zip(cal.values, cal.rel_std, lo, hi, strict=True), strict=True))
    rows = []
    for name, start, value in zip(parameter_names(cal.start.n), parameter_vector(cal.start),
                                  parameter_vector(cal.pantograph), strict=True):
        row = {"parameter": name, "unit": _UNITS[name[0]], "start": start, "value": value}
        if name in est:
            _, s, a, b = est[name]
            row.update(rel_std=s, lo95=a, hi95=b,
                       status="poorly identified" if s > 0.10 else "identified")
        else:
            row.update(rel_std=np.nan, lo95=np.nan, hi95=np.nan,
                       status="not identifiable: held at start" if start > 0 else "fixed at 0")
        rows.append(row)
    return rows


def _row(r: dict) -> str:
    std = "" if np.isnan(r["rel_std"]) else f"{r['rel_std']:.3%}"
    ci = "" if np.isnan(r["lo95"]) else f"{r['lo95']:.6g} – {r['hi95']:.6g}"
    cls = "" if r["status"] == "identified" else " class='warn'"
    return (f"<tr><td>{r['parameter']}</td><td>{r['unit']}</td><td>{r['start']:.6g}</td>"
            f"<td>{r['value']:.6g}</td><td>{std}</td><td>{ci}</td>"
            f"<td{cls}>{r['status']}</td></tr>")


def render_page(cal: Calibration, source: str, versions: dict | None = None) -> str:
    """The calibration page as one HTML string (figures inlined as PNG).

    Parameters
    ----------
    cal : Calibration
        The result.
    source : str
        The rig file, for the heading.
    versions : dict, optional
        Library versions shown at the bottom.

    Returns
    -------
    str
    """
    esc = html.escape
    rows = "".join(_row(r) for r in parameter_rows(cal))
    warn = "".join(f"<li>{esc(w)}</li>" for w in cal.warnings) or "<li>none</li>"
    figs = "".join(f"<p><img alt='figure' src='{uri}'></p>" for uri in _figures(cal))
    lc = cal.load_cell
    lc_text = (f"Butterworth order {lc.order} at {lc.cutoff_hz:g} Hz" if lc and lc.order
               else "no filter")
    meta = (f"{cal.frf.f_hz.size} lines from {cal.frf.f_hz[0]:g} to {cal.frf.f_hz[-1]:g} Hz, "
            f"{cal.frf.periods} periods averaged ({cal.discard} discarded for the transient), "
            f"noise covariance with {cal.frf.dof} degrees of freedom per line; reduced χ² "
            f"{cal.chi2_red:.3f}; {cal.nfev} evaluations of the last fit")
    ver = ", ".join(f"{k} {esc(v)}" for k, v in (versions or {}).items())
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>calibration of {esc(cal.start.name)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:2px 6px;text-align:right}}.warn{{color:#a00}}
img{{max-width:100%}}</style></head><body>
<h1>Rig calibration: {esc(cal.pantograph.name)}</h1>
<p>Rig record <code>{esc(source)}</code>; start model <code>{esc(cal.start.name)}</code>;
accelerometer anti-alias filter: Butterworth order {cal.sensor.aa_order} at
{cal.sensor.cutoff_hz:g} Hz; load cell: {lc_text}. Frequency-domain errors-in-variables fit:
{meta}.</p>
<h2>Warnings</h2><ul class="warn">{warn}</ul>
<h2>Parameters</h2>
<table><tr><th>parameter</th><th>unit</th><th>start</th><th>identified</th>
<th>relative std</th><th>95 % interval</th><th>status</th></tr>{rows}</table>
<p>Intervals are value·exp(±1.96 σ) with σ the standard deviation of the parameter's
logarithm from the inverse Fisher information (scaled by χ² when above 1). The static force
is not seen by a dynamic test and is kept from the start model:
{cal.pantograph.static_force:g} N.</p>
<h2>Frequency responses</h2>{figs}
<p style="font-size:small">{ver}</p></body></html>
"""
