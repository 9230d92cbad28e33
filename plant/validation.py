"""EN 50318:2002 reference-case validation of the coupled simulation.

The reference case of EN 50318:2002 (validation of pantograph-catenary
simulation): catenary preset ``en50318-2002`` (its ``sources`` name where
each parameter comes from), the 2-mass reference pantograph
``en50318-2mass``, 250 and 300 km/h; EN 50317 statistics of the contact
force low-passed at 20 Hz over the two central spans
(:func:`plant.statistics.statistics`), the largest uplift at the supports
inside them, loss of contact. Each quantity must fall in the standard's
acceptance band (:data:`BANDS`). It sits in the plant, beside the model it
validates; ``pantobench validate en50318`` prints it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from pantobench.plant.catenary import Catenary
from pantobench.plant.coupled import run
from pantobench.plant.io import atomic_write
from pantobench.plant.pantograph import Pantograph
from pantobench.plant.statistics import statistics

#: quantity -> (unit, label); order of the printed table.
QUANTITIES: dict[str, tuple[str, str]] = {
    "mean_N": ("N", "mean Fm"),
    "std_N": ("N", "std σ"),
    "stat_max_N": ("N", "Fm+3σ"),
    "stat_min_N": ("N", "Fm-3σ"),
    "max_N": ("N", "actual max"),
    "min_N": ("N", "actual min"),
    "uplift_support_mm": ("mm", "uplift at support"),
    "loss_of_contact_pct": ("%", "loss of contact"),
}

#: EN 50318:2002 acceptance bands of the reference case, per speed (km/h).
BANDS: dict[int, dict[str, tuple[float, float]]] = {
    250: {"mean_N": (110, 120), "std_N": (26, 31), "stat_max_N": (190, 210),
          "stat_min_N": (20, 40), "max_N": (175, 210), "min_N": (50, 75),
          "uplift_support_mm": (48, 55), "loss_of_contact_pct": (0, 0)},
    300: {"mean_N": (110, 120), "std_N": (32, 40), "stat_max_N": (210, 230),
          "stat_min_N": (-5, 20), "max_N": (190, 225), "min_N": (30, 55),
          "uplift_support_mm": (55, 65), "loss_of_contact_pct": (0, 0)},
}


@dataclass(frozen=True)
class Case:
    """One validated speed: the 8 quantities and their verdicts.

    Attributes
    ----------
    speed_kmh : float
        Train speed (km/h).
    model : str
        Catenary solver, ``"modal"`` or ``"fe"``.
    values : dict
        Quantity name (a key of :data:`QUANTITIES`) -> value.
    """

    speed_kmh: float
    model: str
    values: dict

    @property
    def bands(self) -> dict | None:
        """Acceptance bands at this speed, or None if the standard has none for it."""
        return BANDS.get(int(round(self.speed_kmh))) if float(self.speed_kmh).is_integer() \
            else None

    def verdicts(self) -> dict[str, str]:
        """Quantity -> ``"pass"``, ``"FAIL"`` or ``"n/a"`` (no band at this speed).

        Band edges are inclusive, with 1e-9 for round-off.
        """
        bands = self.bands
        out = {}
        for q in QUANTITIES:
            if bands is None:
                out[q] = "n/a"
                continue
            lo, hi = bands[q]
            out[q] = "pass" if lo - 1e-9 <= self.values[q] <= hi + 1e-9 else "FAIL"
        return out

    @property
    def passed(self) -> bool:
        """No quantity outside its band."""
        return all(v != "FAIL" for v in self.verdicts().values())

    def as_json(self) -> dict:
        """Speed, model and the values, for :func:`write_json`."""
        return {"speed_kmh": self.speed_kmh, "model": self.model, **self.values}


def case_values(record) -> dict:
    """The 8 EN 50318 quantities of a run record."""
    st = statistics(record.contact_force, record.dt, window=record.in_window)
    return {
        "mean_N": st.mean, "std_N": st.std, "stat_max_N": st.stat_max,
        "stat_min_N": st.stat_min, "max_N": st.max, "min_N": st.min,
        "uplift_support_mm": 1000.0 * record.max_support_uplift(),
        "loss_of_contact_pct": st.loss_of_contact_pct,
    }


def run_case(speed_kmh: float, model: str = "modal", dt: float = 1.0e-3, **kw) -> Case:
    """Simulate the EN 50318:2002 reference case at one speed.

    Parameters
    ----------
    speed_kmh : float
        Train speed (km/h).
    model : {"modal", "fe"}
        Catenary solver.
    dt : float
        Time step (s).
    **kw
        Passed to :func:`plant.coupled.run` (e.g. ``x_start``), except
        ``catenary_overrides``: fields replaced in the catenary preset.

    Returns
    -------
    Case
    """
    rec = run(Catenary.preset("en50318-2002", **kw.pop("catenary_overrides", {})),
              Pantograph.preset("en50318-2mass"), speed_kmh, model=model, dt=dt, **kw)
    return Case(speed_kmh=float(speed_kmh), model=model, values=case_values(rec))


def format_table(cases: list[Case]) -> str:
    """The printed table of ``pantobench validate en50318``: value, band, verdict."""
    lines = []
    for c in cases:
        lines.append(f"EN 50318:2002 reference case, {c.speed_kmh:g} km/h, {c.model} model")
        lines.append(f"  {'quantity':<20} {'value':>9}  {'band':<14} verdict")
        verdicts = c.verdicts()
        for q, (unit, label) in QUANTITIES.items():
            band = c.bands[q] if c.bands else None
            band_s = f"{band[0]:g}..{band[1]:g} {unit}" if band else "-"
            lines.append(f"  {label:<20} {c.values[q]:>9.2f}  {band_s:<14} {verdicts[q]}")
        lines.append("")
    return "\n".join(lines)


def write_json(cases: list[Case], path) -> Path:
    """Write ``{"cases": [...]}`` atomically."""
    return atomic_write(path, lambda fh: json.dump({"cases": [c.as_json() for c in cases]},
                                                   fh, indent=1), mode="w")
