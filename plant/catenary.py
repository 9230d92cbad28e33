"""Simple catenary: geometry, properties and presets (the model's description).

The FE discretisation is in plant/mesh.py (element matrices plant/beam.py),
the static state in plant/statics.py; :attr:`Catenary.mesh` builds both.

Model
-----
* Contact wire (CW) and messenger wire (MW) are tensioned Euler-Bernoulli
  beams, meshed with 2-node Hermite elements (dofs per node: w, θ). Element
  stiffness = bending (EI) + geometric stiffness of the tension T, both
  consistent; consistent mass ρA.
* Droppers are springs between a CW node and the MW node above it that carry
  tension only. The dynamic model is linear about the static state with every
  dropper in tension; a dropper whose tension would go negative is slack and
  the run adds a correction force that cancels its force (see plant/coupled.py).
  Their own mass (about 0.2 kg) is left out; the clamp masses are lumped at the
  dropper nodes.
* The MW is fixed (w = 0) at every support. The CW is held at each interior
  support by a steady arm: a lumped mass with a vertical spring to ground.
  In the static state the arm carries the CW at its design height (a
  registration arm is installed that way, its pivot taking the static
  reaction); dynamically it adds only its mass and its incremental vertical
  stiffness, zero for a hinged arm (the small pendulum stiffness from the
  stagger pull is neglected). So the arm acts as a constant-force support
  plus its inertia.
  Both wires are pinned at the two line ends (the anchoring; the report
  window stays clear of them).
* Damping is Rayleigh, C = α M + β K.
* Stagger is ignored (vertical model); the wave speed √(T/ρ) of the CW bounds
  the train speed.

Static state: the CW is held at its design height (pre-sag profile, zero for
EN 50318) at dropper and support points, sagging under its own weight in
between; the reactions at the dropper points are the dropper tensions (plus
clamp weights) and load the MW, whose static shape follows. Dynamic runs are
displacements from this state.

Modelling choices and their sources are in the preset table below.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from pantobench.plant import validate as check
from pantobench.plant.mesh import Mesh
from pantobench.plant.statics import GRAVITY, StaticState
from pantobench.plant.validate import InputError

# re-exported: the FE model moved to plant/mesh.py, plant/beam.py and plant/statics.py
__all__ = ["GRAVITY", "PRESETS", "Catenary", "Mesh", "StaticState", "Wire"]


@dataclass(frozen=True)
class Wire:
    """A tensioned wire: tension (N), mass per length (kg/m), bending stiffness (N m²)."""

    tension: float
    mass_per_length: float
    bending_stiffness: float

    @property
    def wave_speed(self) -> float:
        """Transverse wave speed √(T/ρ) of the taut string (m/s)."""
        return float(np.sqrt(self.tension / self.mass_per_length))


@dataclass(frozen=True)
class Catenary:
    """Geometry and properties of a simple catenary.

    Parameters
    ----------
    name : str
        Preset name or ``"custom"``.
    n_spans : int
        Number of spans.
    span : float
        Span length (m).
    encumbrance : float
        System height MW-CW at the supports (m); informational in the
        vertical model (dropper lengths).
    droppers : tuple of float
        Dropper positions measured from the start of each span (m), in (0, span).
    contact_wire, messenger : Wire
    dropper_stiffness : float
        Dropper stiffness in tension (N/m); zero in compression.
    clamp_mass_cw, clamp_mass_mw : float
        Dropper clamp masses lumped at the CW and MW nodes (kg).
    steady_arm_mass : float
        Mass lumped at the CW at each interior support (kg).
    steady_arm_stiffness : float
        Vertical stiffness of the steady arm (N/m).
    presag : float
        Mid-span pre-sag of the CW as a fraction of the span (e.g. 1/1000).
    rayleigh_alpha, rayleigh_beta : float
        Rayleigh damping C = α M + β K (1/s, s).
    contact_stiffness : float
        Penalty stiffness of the pantograph-wire contact (N/m).
    element_length : float
        Target FE element length (m); every dropper and support is a node.
    """

    name: str
    n_spans: int
    span: float
    encumbrance: float
    droppers: tuple
    contact_wire: Wire
    messenger: Wire
    dropper_stiffness: float
    clamp_mass_cw: float
    clamp_mass_mw: float
    steady_arm_mass: float
    steady_arm_stiffness: float
    presag: float
    rayleigh_alpha: float
    rayleigh_beta: float
    contact_stiffness: float
    element_length: float = 0.375
    sources: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        if int(self.n_spans) != self.n_spans or self.n_spans < 3:
            raise InputError(f"n_spans must be an integer >= 3, got {self.n_spans!r}")
        check.positive_array("span", self.span)
        check.positive_array("encumbrance", self.encumbrance)
        for wname in ("contact_wire", "messenger"):
            w = getattr(self, wname)
            check.positive_array(f"{wname}.tension", w.tension)
            check.positive_array(f"{wname}.mass_per_length", w.mass_per_length)
            check.non_negative_array(f"{wname}.bending_stiffness", w.bending_stiffness)
        d = check.finite_array("droppers", self.droppers)
        if d.ndim != 1 or d.size == 0:
            raise InputError(f"droppers must list at least one position, got {self.droppers!r}")
        bad = (d <= 0) | (d >= self.span)
        if bad.any():
            raise InputError(f"dropper position {d[bad][0]!r} m lies outside its span "
                             f"(0, {self.span!r}) m")
        if np.any(np.diff(np.sort(d)) <= 0):
            raise InputError(f"dropper positions must be distinct, got {self.droppers!r}")
        check.positive_array("dropper_stiffness", self.dropper_stiffness)
        for name in ("clamp_mass_cw", "clamp_mass_mw", "steady_arm_mass",
                     "steady_arm_stiffness", "rayleigh_alpha", "rayleigh_beta"):
            check.non_negative_array(name, getattr(self, name))
        check.finite_array("presag", self.presag)
        check.positive_array("contact_stiffness", self.contact_stiffness)
        check.positive_array("element_length", self.element_length)
        if self.element_length > min(np.diff(np.concatenate([[0.0], np.sort(d), [self.span]]))):
            raise InputError(f"element_length {self.element_length!r} m is longer than the "
                             "shortest dropper interval")
        object.__setattr__(self, "droppers", tuple(float(v) for v in np.sort(d)))

    # ---------------------------------------------------------------- basics
    @classmethod
    def preset(cls, name: str, **overrides) -> Catenary:
        """Named catenary preset, optionally with some fields replaced.

        Parameters
        ----------
        name : str
            Preset name, a key of :data:`PRESETS` (``en50318-2002`` or
            ``benchmark-2015``).
        **overrides
            Field values replacing the preset's (e.g. ``element_length``);
            the result is validated like any :class:`Catenary`.

        Returns
        -------
        Catenary
            The preset itself without overrides, else a modified copy.

        Raises
        ------
        InputError
            If ``name`` is not a preset or an override is invalid.
        """
        check.choice("catenary preset", name, PRESETS)
        return replace(PRESETS[name], **overrides) if overrides else PRESETS[name]

    @property
    def length(self) -> float:
        """Total line length ``n_spans * span`` (m)."""
        return self.n_spans * self.span

    @property
    def wave_speed(self) -> float:
        """Contact-wire wave speed √(T/ρ) (m/s)."""
        return self.contact_wire.wave_speed

    @property
    def support_positions(self) -> np.ndarray:
        """Positions of the ``n_spans + 1`` supports, line ends included (m)."""
        return np.arange(self.n_spans + 1) * self.span

    @property
    def dropper_positions(self) -> np.ndarray:
        """Absolute dropper positions along the line (m)."""
        base = np.arange(self.n_spans)[:, None] * self.span
        return (base + np.asarray(self.droppers)[None, :]).ravel()

    def presag_profile(self, x) -> np.ndarray:
        """Design height of the CW (m, negative = below the support level).

        A parabola in each span, zero at the supports and ``-presag * span``
        at mid-span.

        Parameters
        ----------
        x : float or array_like
            Positions along the line (m).

        Returns
        -------
        ndarray
            Design height at each position (m), same shape as ``x``.
        """
        xi = np.mod(np.asarray(x, dtype=float), self.span) / self.span
        return -4.0 * self.presag * self.span * xi * (1.0 - xi)

    def check_speed(self, speed_kmh: float) -> float:
        """Validate a train speed; returns it in m/s. Warns above 0.7 c.

        Parameters
        ----------
        speed_kmh : float
            Train speed (km/h), > 0.

        Returns
        -------
        float
            The speed in m/s.

        Raises
        ------
        InputError
            If the speed is not positive or is at or above the contact-wire
            wave speed c (:attr:`wave_speed`).

        Warns
        -----
        UserWarning
            Above 0.7 c, where Doppler stiffening makes results sensitive.
        """
        import warnings

        v = float(check.positive_array("speed", speed_kmh)) / 3.6
        c = self.wave_speed
        if v >= c:
            raise InputError(f"speed {speed_kmh!r} km/h is at or above the contact-wire wave "
                             f"speed {c * 3.6:.1f} km/h")
        if v > 0.7 * c:
            warnings.warn(f"speed {speed_kmh!r} km/h exceeds 0.7 of the contact-wire wave speed "
                          f"({0.7 * c * 3.6:.1f} km/h): Doppler stiffening makes results "
                          "sensitive", stacklevel=2)
        return v

    @cached_property
    def mesh(self) -> Mesh:
        """FE discretisation of this line (:class:`plant.mesh.Mesh`), built once."""
        return Mesh(self)


# ------------------------------------------------------------------- presets
_CW_AC120 = Wire(tension=20000.0, mass_per_length=1.35, bending_stiffness=195.0)

PRESETS: dict[str, Catenary] = {
    "en50318-2002": Catenary(
        name="en50318-2002", n_spans=10, span=60.0, encumbrance=1.2,
        droppers=tuple(4.5 + 6.375 * i for i in range(9)),
        contact_wire=_CW_AC120,
        messenger=Wire(tension=16000.0, mass_per_length=1.07, bending_stiffness=131.7),
        dropper_stiffness=1.0e5, clamp_mass_cw=0.195, clamp_mass_mw=0.165,
        steady_arm_mass=1.0, steady_arm_stiffness=0.0, presag=0.0,
        rayleigh_alpha=0.0125, rayleigh_beta=1.0e-4, contact_stiffness=5.0e4,
        sources={
            "geometry, wires, droppers": "EN 50318:2002 reference model as reproduced in the "
            "literature",
            "bending stiffness": "not in the reference list; CW 195 N m² and MW 131.7 N m² from "
            "the 2015 benchmark catenary (Bruni et al., VSD 53(3)) for the same wire types",
            "clamp masses": "0.195 kg (CW) and 0.165 kg (MW): values used with the EN 50318 "
            "reference model in the literature; not checked against the standard's text",
            "steady arm": "hinged registration arm: 1 kg lumped at the CW, no vertical "
            "spring (the hinge carries no vertical moment); a modelling choice",
            "damping": "Rayleigh α = 0.0125 1/s, β = 1e-4 s, the values of the 2015 benchmark",
            "contact stiffness": "50 kN/m, the penalty value of the reference model",
        },
    ),
    "benchmark-2015": Catenary(
        name="benchmark-2015", n_spans=10, span=55.0, encumbrance=1.2,
        droppers=tuple(4.5 + 5.75 * i for i in range(9)),
        contact_wire=Wire(tension=22000.0, mass_per_length=1.35, bending_stiffness=195.0),
        messenger=Wire(tension=16000.0, mass_per_length=1.08, bending_stiffness=131.7),
        dropper_stiffness=1.0e5, clamp_mass_cw=0.195, clamp_mass_mw=0.165,
        steady_arm_mass=1.0, steady_arm_stiffness=0.0, presag=0.055 / 55.0,
        rayleigh_alpha=0.0125, rayleigh_beta=1.0e-4, contact_stiffness=5.0e4,
        sources={
            "wires, span, pre-sag": "2015 pantograph-catenary benchmark (Bruni et al., VSD "
            "53(3)), figures as summarised for this project, not re-read from the paper: "
            "55 m spans, CW 22 kN / 1.35 kg/m / 195 N m², "
            "MW 16 kN / 1.08 kg/m / 131.7 N m², 9 droppers, 55 mm pre-sag",
            "dropper positions": "ASSUMED, not from the paper: symmetric, 4.5 m from each "
            "support, 5.75 m apart; this preset is not validated against the benchmark",
            "encumbrance, clamps, steady arm, contact": "same choices as en50318-2002",
            "damping": "Rayleigh α = 0.0125 1/s, β = 1e-4 s (2015 benchmark)",
        },
    ),
}
