"""The catenary-solver interface the coupled time loop relies on.

:class:`CatenarySolver` names every method :func:`plant.coupled.run` and its
time loop call on a catenary solver; the two implementations are the FE
oracle (:class:`plant.fe.FESolver`) and the modal model
(:class:`plant.modal.ModalSolver`). Either is linear about the static state
with every dropper taut; the contact force λ and the dropper corrections τ
(which cancel the force of a dropper that would push) are the only
nonlinear, local forces, solved by the loop on the Newmark compliances the
solver reports and then superposed (:meth:`CatenarySolver.combine`).

A contact-point location ``loc`` is the tuple ``(element, dofs, weights)``
of :func:`locate_all`: the contact-wire element holding the point, its four
free dofs and the Hermite weights that give the wire displacement there.

Call order
----------
Before the loop::

    set_static_load(loc0, F0)           # initial state; may be repeated
    support_uplift(loc0, F0, [], [])    # initial record row
    dropper_block()                     # once

Each step, in exactly this order (``u_lin`` is what ``predictor`` returned,
``resp_c`` what ``contact_response`` returned)::

    predictor()
    contact_response(loc)
    cw_at(u_lin, loc)
    contact_self(loc, resp_c)
    dropper_s(u_lin)
    contact_s(loc, resp_c)
    contact_cw_of_dropper(loc)
    combine(u_lin, resp_c, lam, tau, active)
    commit(u_new)
    support_uplift(loc, lam, tau, active)

``contact_response(loc)`` must come first in a step: ``cw_at``,
``contact_s`` and ``contact_cw_of_dropper`` may reuse what it computed for
the same ``loc`` object (the modal solver keeps the mode shapes at the
contact point and their dropper elongations from it, and raises if called
for another location). ``support_uplift`` reads the committed state.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class CatenarySolver(ABC):
    """One catenary model advanced by the coupled run's Newmark loop.

    Attributes
    ----------
    name : str
        ``"fe"`` or ``"modal"`` (the ``model`` of the run record).
    mesh : plant.mesh.Mesh
        The FE mesh (locations of the contact point refer to it).
    fb_drop : ndarray
        Response of the solver's unknowns to unit dropper corrections (CW
        pushed up, MW down), one column per dropper; used by :meth:`combine`.
    """

    name: str
    mesh: object
    fb_drop: np.ndarray

    @abstractmethod
    def set_static_load(self, loc, force: float) -> tuple[float, np.ndarray]:
        """Set the static state under ``force`` at ``loc``; return the CW displacement there.

        Parameters
        ----------
        loc : tuple
            Contact-point location ``(element, dofs, weights)`` of :func:`locate`.
        force : float
            Upward force on the CW at ``loc`` (N), the static uplift F0.

        Returns
        -------
        cw : float
            CW displacement at ``loc`` (m).
        s : ndarray, shape (n_droppers,)
            Elongation (MW minus CW, m) of every dropper.
        """

    @abstractmethod
    def predictor(self) -> np.ndarray:
        """Newmark predictor of the next step with no local force (the solver's unknowns)."""

    @abstractmethod
    def contact_response(self, loc) -> np.ndarray:
        """Response of the next step to a unit upward force on the CW at ``loc``."""

    @abstractmethod
    def cw_at(self, u: np.ndarray, loc) -> float:
        """CW displacement at ``loc`` for the unknowns ``u`` (m)."""

    @abstractmethod
    def contact_self(self, loc, resp_c: np.ndarray) -> float:
        """CW displacement at ``loc`` per unit contact force (m/N)."""

    @abstractmethod
    def dropper_s(self, u: np.ndarray) -> np.ndarray:
        """Dropper elongations ``s`` for the unknowns ``u`` (m)."""

    @abstractmethod
    def contact_s(self, loc, resp_c: np.ndarray) -> np.ndarray:
        """Dropper elongations per unit contact force at ``loc`` (m/N)."""

    @abstractmethod
    def dropper_block(self) -> np.ndarray:
        """Dropper elongations per unit dropper correction, droppers x droppers (m/N)."""

    @abstractmethod
    def contact_cw_of_dropper(self, loc) -> np.ndarray:
        """CW displacement at ``loc`` per unit correction of each dropper (m/N).

        Parameters
        ----------
        loc : tuple
            Contact-point location ``(element, dofs, weights)`` of :func:`locate`;
            the same object as the step's :meth:`contact_response`.

        Returns
        -------
        ndarray, shape (n_droppers,)
            CW displacement at ``loc`` per unit correction τ_j of dropper j.
        """

    @abstractmethod
    def commit(self, u_new: np.ndarray) -> None:
        """Accept ``u_new`` as the next state (Newmark update of velocity, acceleration)."""

    @abstractmethod
    def support_uplift(self, loc, lam: float, tau: np.ndarray,
                       active: np.ndarray) -> np.ndarray:
        """CW uplift at every support (m) of the committed state.

        Parameters
        ----------
        loc : tuple
            Contact-point location ``(element, dofs, weights)`` of :func:`locate`.
        lam : float
            Contact force λ of the step at ``loc`` (N).
        tau : ndarray, shape (n_active,)
            Corrections of the ``active`` droppers (N).
        active : ndarray of int, shape (n_active,)
            Indices of the droppers with a correction.

        Returns
        -------
        ndarray, shape (n_supports,)
            CW displacement at each support (m), zero at the pinned line ends.

        Notes
        -----
        The FE model reads its committed displacement and ignores the local
        forces; the modal model adds their static-residual share.
        """

    def combine(self, u_lin, resp_c, lam, tau, active) -> np.ndarray:
        """Predictor + λ × contact response + Σ τ_j × dropper-correction responses.

        Parameters
        ----------
        u_lin : ndarray
            The step's :meth:`predictor`.
        resp_c : ndarray
            The step's :meth:`contact_response`.
        lam : float
            Contact force λ (N).
        tau : ndarray, shape (n_active,)
            Corrections of the ``active`` droppers (N).
        active : ndarray of int, shape (n_active,)
            Indices of the droppers with a correction (columns of ``fb_drop``).

        Returns
        -------
        ndarray
            The solver's unknowns of the new step, to pass to :meth:`commit`.
        """
        u = u_lin + lam * resp_c
        if active.size:
            u = u + self.fb_drop[:, active] @ tau
        return u


def locate_all(mesh, xs) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Contact-point locations ``(element, dofs, weights)`` on the CW, one per position.

    Fixed dofs get index 0 and weight 0, so every solver can use them unmasked.

    Parameters
    ----------
    mesh : plant.mesh.Mesh
        The FE mesh.
    xs : array_like, shape (n,)
        Positions along the line (m).

    Returns
    -------
    list of tuple
        Per position: the CW element index (int), its four free dofs
        (ndarray of int, shape (4,)) and their Hermite weights (ndarray, shape (4,)).
    """
    e, idx, w = mesh.cw_elements(xs)
    fixed = idx < 0
    idx, w = np.where(fixed, 0, idx), np.where(fixed, 0.0, w)
    return [(int(e[i]), idx[i], w[i]) for i in range(e.size)]


def locate(mesh, x: float) -> tuple[int, np.ndarray, np.ndarray]:
    """:func:`locate_all` for one position ``x`` (m)."""
    return locate_all(mesh, np.array([x], dtype=float))[0]
