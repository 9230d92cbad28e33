"""The self-contained HTML page of ``pantobench calibrate`` (:func:`render_page`).

Shows what the identification rests on, so a reader can judge it: measured
and fitted frequency responses (magnitude and phase, with the measured ±2σ
band), the whitened residuals (unit variance if model and noise description
hold), the parameter table with start value, identified value, relative
standard deviation and 95 % interval, and every warning — parameters the
Fisher information says the test cannot identify first.
"""

from __future__ import annotations

import numpy as np

from pantobench.calibration.identify import Z95, Calibration, parameter_names, parameter_vector
from pantobench.reporting.render import data_uri, environment, figure, plain_text

_UNITS = {"m": "kg", "k": "N/m", "c": "N s/m"}


@plain_text
def _figures(cal: Calibration) -> list[str]:
    f, h, fit, sd = cal.frf.f_hz, cal.frf.h, cal.fitted, cal.frf.h_std
    fig, ax = figure(9.0, 6.0, 2, 2, sharex=True)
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
    out = [data_uri(fig, dpi=100)]
    fig, ax = figure(9.0, 2.8, 1, 2)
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
    out.append(data_uri(fig, dpi=100))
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


def _display(r: dict) -> dict:
    """A parameter row as the page prints it."""
    return {"parameter": r["parameter"], "unit": r["unit"], "start": f"{r['start']:.6g}",
            "value": f"{r['value']:.6g}",
            "std": "" if np.isnan(r["rel_std"]) else f"{r['rel_std']:.3%}",
            "ci": "" if np.isnan(r["lo95"]) else f"{r['lo95']:.6g} – {r['hi95']:.6g}",
            "status": r["status"], "warn": r["status"] != "identified"}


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
    lc = cal.load_cell
    meta = (f"{cal.frf.f_hz.size} lines from {cal.frf.f_hz[0]:g} to {cal.frf.f_hz[-1]:g} Hz, "
            f"{cal.frf.periods} periods averaged ({cal.discard} discarded for the transient), "
            f"noise covariance with {cal.frf.dof} degrees of freedom per line; reduced χ² "
            f"{cal.chi2_red:.3f}; {cal.nfev} evaluations of the last fit")
    return environment().get_template("calibration.html.j2").render(
        name=cal.pantograph.name, start_name=cal.start.name, source=source,
        antialias=f"Butterworth order {cal.sensor.aa_order} at {cal.sensor.cutoff_hz:g} Hz",
        load_cell=(f"Butterworth order {lc.order} at {lc.cutoff_hz:g} Hz" if lc and lc.order
                   else "no filter"),
        meta=meta, warnings=list(cal.warnings), rows=[_display(r) for r in parameter_rows(cal)],
        static_force=f"{cal.pantograph.static_force:g}", figures=_figures(cal),
        versions=", ".join(f"{k} {v}" for k, v in (versions or {}).items()))
