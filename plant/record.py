"""The record of one coupled run, and its CSV/NPZ files (written atomically)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from pantobench.plant.io import atomic_write
from pantobench.plant.validate import InputError


@dataclass(frozen=True)
class RunRecord:
    """One pantograph run under a catenary.

    Attributes
    ----------
    t : ndarray (n,)
        Time (s).
    x : ndarray (n,)
        Position of the contact point along the line (m).
    contact_force : ndarray (n,)
        Contact force P (N, compressive positive; 0 = loss of contact).
    panto_states : ndarray (n, 2N)
        Pantograph states [positions, velocities] relative to static
        equilibrium under F0, frame first (the estimator convention).
    panto_acc : ndarray (n, N)
        Pantograph accelerations (m/s²); the last two columns are what the
        accelerometers measure.
    support_x : ndarray (s,)
        Support positions (m).
    support_uplift : ndarray (n, s)
        Contact-wire uplift at each support (m, from the static state).
    dropper_slack : ndarray (n, d) of bool
        Dropper slack at each step.
    window : (float, float)
        Report window along the line (m): the central spans.
    speed_kmh, dt, catenary, pantograph, model, static_force
        Run metadata.
    """

    t: np.ndarray
    x: np.ndarray
    contact_force: np.ndarray
    panto_states: np.ndarray
    panto_acc: np.ndarray
    support_x: np.ndarray
    support_uplift: np.ndarray
    dropper_slack: np.ndarray
    window: tuple
    speed_kmh: float
    dt: float
    catenary: str
    pantograph: str
    model: str
    static_force: float

    @property
    def in_window(self) -> np.ndarray:
        """Boolean mask of the samples inside the report window."""
        return (self.x >= self.window[0]) & (self.x <= self.window[1])

    @property
    def loss_of_contact(self) -> np.ndarray:
        """Boolean mask of samples without contact."""
        return self.contact_force <= 0.0

    @property
    def acc(self) -> np.ndarray:
        """True accelerations of the two top masses, shape (n, 2)."""
        return self.panto_acc[:, -2:]

    def max_support_uplift(self) -> float:
        """Largest CW uplift (m) at the supports inside the report window, over the run."""
        inside = (self.support_x >= self.window[0]) & (self.support_x <= self.window[1])
        return float(self.support_uplift[:, inside].max())

    def dropper_slack_events(self) -> int:
        """Number of times a dropper goes slack (transitions taut -> slack)."""
        s = self.dropper_slack.astype(np.int8)
        return int((np.diff(s, axis=0) > 0).sum())

    def meta(self) -> dict:
        """The fields that are not arrays (``window`` and the run metadata), by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if not isinstance(getattr(self, f.name), np.ndarray)}

    # ------------------------------------------------------------------- io
    def save(self, path) -> Path:
        """Write to ``.npz`` (everything) or ``.csv`` (time series), atomically.

        Parameters
        ----------
        path : str or Path
            Target file; the suffix ``.npz`` or ``.csv`` (any case) picks the
            format. The ``.npz`` holds every array and the :meth:`meta` as
            JSON; the ``.csv`` is :meth:`to_frame`.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        InputError
            If the suffix is neither ``.npz`` nor ``.csv``.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".npz", ".csv"):
            raise InputError(f"output file must end in .npz or .csv, got {str(path)!r}")
        if suffix == ".npz":
            arrays = {k: v for k, v in asdict(self).items() if isinstance(v, np.ndarray)}
            return atomic_write(path, lambda fh: np.savez_compressed(
                fh, meta=json.dumps(self.meta()), **arrays))
        return atomic_write(path, lambda fh: self.to_frame().to_csv(fh, index=False), mode="w")

    @classmethod
    def load(cls, path) -> RunRecord:
        """Read a record written by :meth:`save` to an ``.npz`` file.

        Parameters
        ----------
        path : str or Path
            The ``.npz`` file (a ``.csv`` cannot be read back).

        Returns
        -------
        RunRecord
            The saved record.
        """
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            meta["window"] = tuple(meta["window"])
            arrays = {k: data[k] for k in data.files if k != "meta"}
        return cls(**arrays, **meta)

    def to_frame(self):
        """The time series as a ``pandas.DataFrame``, one row per step.

        Columns: ``t_s``, ``x_m``, ``contact_force_N``; the pantograph
        positions ``y1_m``.., velocities ``v1_m_s``.. and accelerations
        ``a1_m_s2``.. (frame first); ``uplift_support_<x>m_m`` per support;
        ``slack_droppers`` (number of slack droppers) and ``in_window``.
        """
        import pandas as pd

        n = self.panto_acc.shape[1]
        cols = {"t_s": self.t, "x_m": self.x, "contact_force_N": self.contact_force}
        for i in range(n):
            cols[f"y{i + 1}_m"] = self.panto_states[:, i]
        for i in range(n):
            cols[f"v{i + 1}_m_s"] = self.panto_states[:, n + i]
        for i in range(n):
            cols[f"a{i + 1}_m_s2"] = self.panto_acc[:, i]
        for j, xs in enumerate(self.support_x):
            cols[f"uplift_support_{xs:g}m_m"] = self.support_uplift[:, j]
        cols["slack_droppers"] = self.dropper_slack.sum(axis=1)
        cols["in_window"] = self.in_window
        return pd.DataFrame(cols)
