"""Newmark time integration constants, shared by every solver of the coupled run.

The rule is Newmark's average-acceleration method (γ = 1/2, β = 1/4):
unconditionally stable and free of numerical damping for linear systems
(Newmark 1959, J. Eng. Mech. Div. 85(EM3); the constants ``a0``-``a5`` are
the usual effective-stiffness form, e.g. Bathe, *Finite Element Procedures*,
§9.2.4). Catenary and pantograph use the same rule and step, so their
responses stay in phase.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BETA, GAMMA = 0.25, 0.5
#: Largest step the coupled run accepts (s): 25 steps per period at 20 Hz, the
#: top of the EN 50317 evaluation band, keeps the period error of the rule
#: below 0.6 % there (relative period elongation ≈ (ω dt)² / 12).
MAX_DT = 2.0e-3


@dataclass(frozen=True)
class Newmark:
    """Newmark constants for a step ``dt``.

    Parameters
    ----------
    dt : float
        Time step (s).

    Notes
    -----
    With ``K_eff = K + a0 M + a1 C`` the new displacement solves
    ``K_eff u' = f' + M (a0 u + a2 v + a3 a) + C (a1 u + a4 v + a5 a)``;
    :meth:`rhs` gives the two brackets and :meth:`advance` the new velocity
    and acceleration.
    """

    dt: float

    @property
    def a0(self) -> float:
        """1 / (β dt²)."""
        return 1.0 / (BETA * self.dt**2)

    @property
    def a1(self) -> float:
        """γ / (β dt)."""
        return GAMMA / (BETA * self.dt)

    @property
    def a2(self) -> float:
        """1 / (β dt)."""
        return 1.0 / (BETA * self.dt)

    @property
    def a3(self) -> float:
        """1 / (2β) - 1."""
        return 1.0 / (2 * BETA) - 1.0

    @property
    def a4(self) -> float:
        """γ / β - 1."""
        return GAMMA / BETA - 1.0

    @property
    def a5(self) -> float:
        """Constant ``dt / 2 (γ / β - 2)`` (s)."""
        return self.dt / 2.0 * (GAMMA / BETA - 2.0)

    def rhs(self, u, v, a) -> tuple[np.ndarray, np.ndarray]:
        """The (mass, damping) parts of the effective load: M @ first + C @ second.

        Parameters
        ----------
        u, v, a : ndarray
            Displacement, velocity and acceleration of the current step.

        Returns
        -------
        rm, rc : ndarray
            ``a0 u + a2 v + a3 a`` and ``a1 u + a4 v + a5 a``, same shape as ``u``.
        """
        return (self.a0 * u + self.a2 * v + self.a3 * a,
                self.a1 * u + self.a4 * v + self.a5 * a)

    def advance(self, u_new, u, v, a) -> tuple[np.ndarray, np.ndarray]:
        """New velocity and acceleration from the new displacement ``u_new``.

        Parameters
        ----------
        u_new : ndarray
            Displacement of the new step.
        u, v, a : ndarray
            Displacement, velocity and acceleration of the current step.

        Returns
        -------
        v_new, a_new : ndarray
            Velocity and acceleration of the new step.
        """
        a_new = self.a0 * (u_new - u) - self.a2 * v - self.a3 * a
        v_new = v + self.dt * ((1 - GAMMA) * a + GAMMA * a_new)
        return v_new, a_new
