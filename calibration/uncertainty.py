"""The ``[uncertainty]`` table of a pantograph TOML, and models drawn from it.

Two forms, not mixed:

* **covariance** (written by ``pantobench calibrate``)::

      [uncertainty]
      parameters = ["m1", "m2", "k2", ...]
      log_covariance = [[...], ...]   # of the natural logs of those parameters

* **tolerances** (a data sheet): ``masses_rel``, ``stiffness_rel``,
  ``damping_rel`` (relative standard deviations) and/or ``masses_std``,
  ``stiffness_std``, ``damping_std`` (absolute, kg, N/m, N s/m), each one
  number for all entries or one per entry (frame first); independent.

Every parameter is drawn log-normally around its nominal value (the median):
``ln p ~ N(ln p0, Σ)``, which keeps masses and stiffnesses positive. A
relative std ``r`` becomes ``σ_log = sqrt(ln(1 + r²))``, so the drawn value's
standard deviation equals ``r`` times its median's log-normal mean factor;
an absolute std ``s`` is ``r = s / p0``. A parameter whose nominal value is 0
cannot be drawn this way and must carry no uncertainty. Draws use
``numpy.random.default_rng(seed)`` standard normals, ``(count, p)`` in the
order of :attr:`ModelUncertainty.names`, so the same seed gives the same
models for every estimator (common random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pantobench.calibration.identify import parameter_names, parameter_vector, with_parameters
from pantobench.plant import Pantograph
from pantobench.plant.validate import InputError

_GROUPS = ("masses", "stiffness", "damping")
_TOLERANCE_KEYS = tuple(f"{g}_{kind}" for g in _GROUPS for kind in ("rel", "std"))
_COVARIANCE_KEYS = ("parameters", "log_covariance")


@dataclass(frozen=True, eq=False)
class ModelUncertainty:
    """Log-normal uncertainty of a pantograph's parameters (module docstring).

    Attributes
    ----------
    nominal : plant.Pantograph
        The median model.
    names : tuple of str
        Parameters that vary (:func:`calibration.identify.parameter_names`).
    log_cov : ndarray, shape (p, p)
        Covariance of their natural logs.
    source : str
        ``"covariance"`` or ``"tolerances"``.
    """

    nominal: Pantograph
    names: tuple
    log_cov: np.ndarray
    source: str = "covariance"

    @property
    def rel_std(self) -> np.ndarray:
        """Standard deviations of the logs of :attr:`names`."""
        return np.sqrt(np.diag(self.log_cov))

    def draw(self, count: int, seed) -> list[Pantograph]:
        """``count`` models drawn from the uncertainty (module docstring).

        Parameters
        ----------
        count : int
            Number of models.
        seed : int or numpy.random.SeedSequence
            Source of the standard normals.

        Returns
        -------
        list of plant.Pantograph
            Named ``<nominal>#<i>``.
        """
        lam, vec = np.linalg.eigh(self.log_cov)
        root = vec * np.sqrt(np.clip(lam, 0, None))
        xi = np.random.default_rng(seed).standard_normal((count, len(self.names)))
        all_names = parameter_names(self.nominal.n)
        idx = [all_names.index(k) for k in self.names]
        base = parameter_vector(self.nominal)
        out = []
        for i, x in enumerate(xi):
            v = base.copy()
            v[idx] = base[idx] * np.exp(root @ x)
            out.append(with_parameters(self.nominal, v, name=f"{self.nominal.name}#{i}"))
        return out

    def table(self) -> dict:
        """The covariance form of the ``[uncertainty]`` table, for writing."""
        return {"parameters": list(self.names),
                "log_covariance": [list(map(float, row)) for row in self.log_cov]}

    @classmethod
    def from_table(cls, table, nominal: Pantograph, where: str) -> ModelUncertainty:
        """Parse an ``[uncertainty]`` table.

        Parameters
        ----------
        table : dict
            The TOML table.
        nominal : plant.Pantograph
            The file's pantograph.
        where : str
            File name for messages.

        Returns
        -------
        ModelUncertainty

        Raises
        ------
        InputError
            Unknown or mixed keys, wrong lengths, negative values, a covariance
            that is not symmetric positive semi-definite, uncertainty on a
            zero parameter.
        """
        if not isinstance(table, dict) or not table:
            raise InputError(f"{where}: [uncertainty] must be a non-empty table")
        keys = set(table)
        unknown = keys - set(_TOLERANCE_KEYS) - set(_COVARIANCE_KEYS)
        if unknown:
            raise InputError(f"{where} [uncertainty]: unknown key {sorted(unknown)[0]!r} "
                             f"(valid: {', '.join(_COVARIANCE_KEYS + _TOLERANCE_KEYS)})")
        if keys & set(_COVARIANCE_KEYS) and keys & set(_TOLERANCE_KEYS):
            raise InputError(f"{where} [uncertainty]: give parameters + log_covariance or "
                             "tolerances (*_rel, *_std), not both")
        if keys & set(_COVARIANCE_KEYS):
            unc = _covariance(table, nominal, where)
        else:
            unc = _tolerances(table, nominal, where)
        base = dict(zip(parameter_names(nominal.n), parameter_vector(nominal), strict=True))
        for name, s in zip(unc.names, unc.rel_std, strict=True):
            if base[name] == 0 and s > 0:
                raise InputError(f"{where} [uncertainty]: {name} is 0 and cannot be uncertain "
                                 "(parameters are drawn log-normally)")
        return unc


def _covariance(table: dict, nominal: Pantograph, where: str) -> ModelUncertainty:
    names, cov = table.get("parameters"), table.get("log_covariance")
    valid = parameter_names(nominal.n)
    if not isinstance(names, list) or not names or cov is None:
        raise InputError(f"{where} [uncertainty]: needs both parameters (a list of names) "
                         "and log_covariance")
    for name in names:
        if name not in valid:
            raise InputError(f"{where} [uncertainty]: unknown parameter {name!r} "
                             f"(this {nominal.n}-mass pantograph has {', '.join(valid)})")
    if len(set(names)) != len(names):
        raise InputError(f"{where} [uncertainty]: parameters lists a name twice")
    try:
        mat = np.asarray(cov, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where} [uncertainty]: log_covariance must be a square table of "
                         "numbers") from None
    if mat.shape != (len(names), len(names)) or not np.isfinite(mat).all():
        raise InputError(f"{where} [uncertainty]: log_covariance must be a finite "
                         f"{len(names)}x{len(names)} matrix, got shape {mat.shape}")
    scale = max(1e-300, np.abs(mat).max())
    if np.abs(mat - mat.T).max() > 1e-9 * scale:
        raise InputError(f"{where} [uncertainty]: log_covariance is not symmetric")
    if np.linalg.eigvalsh(mat).min() < -1e-9 * scale:
        raise InputError(f"{where} [uncertainty]: log_covariance is not positive semi-definite")
    return ModelUncertainty(nominal, tuple(names), mat, "covariance")


def _tolerances(table: dict, nominal: Pantograph, where: str) -> ModelUncertainty:
    n = nominal.n
    rel = np.zeros(3 * n)
    base = parameter_vector(nominal)
    for g, group in enumerate(_GROUPS):
        sl = slice(g * n, (g + 1) * n)
        for kind in ("rel", "std"):
            key = f"{group}_{kind}"
            if key not in table:
                continue
            if f"{group}_rel" in table and f"{group}_std" in table:
                raise InputError(f"{where} [uncertainty]: give {group}_rel or {group}_std, "
                                 "not both")
            v = table[key]
            items = v if isinstance(v, list) else [v] * n
            if len(items) != n or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                      or not np.isfinite(x) or x < 0 for x in items):
                raise InputError(f"{where} [uncertainty]: {key} must be a number >= 0 or "
                                 f"{n} of them, got {v!r}")
            vals = np.asarray(items, float)
            if kind == "std":
                if np.any((base[sl] == 0) & (vals > 0)):
                    raise InputError(f"{where} [uncertainty]: {key} gives a std to a "
                                     f"{group[:-1] if group == 'masses' else group} of 0")
                vals = np.divide(vals, base[sl], out=np.zeros(n), where=base[sl] > 0)
            rel[sl] = np.where(base[sl] > 0, vals, 0.0)
    keep = rel > 0
    if not keep.any():
        raise InputError(f"{where} [uncertainty]: every tolerance is 0")
    names = tuple(k for k, f in zip(parameter_names(n), keep, strict=True) if f)
    return ModelUncertainty(nominal, names, np.diag(np.log1p(rel[keep] ** 2)), "tolerances")


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v))


def pantograph_toml(pantograph: Pantograph, uncertainty: ModelUncertainty | None = None,
                    comment: str = "") -> str:
    """A pantograph TOML text (the layout ``studies.userfiles`` reads), with ``[uncertainty]``.

    Parameters
    ----------
    pantograph : plant.Pantograph
        Values written with full precision.
    uncertainty : ModelUncertainty, optional
        Written in the covariance form.
    comment : str
        Lines written as ``#`` comments at the top.

    Returns
    -------
    str
    """
    lines = [f"# {c}" for c in comment.splitlines()]
    for key in ("name", "note"):
        lines.append(f"{key} = {_toml_value(getattr(pantograph, key))}")
    for key in _GROUPS:
        lines.append(f"{key} = {_toml_value(getattr(pantograph, key))}")
    lines.append(f"static_force = {_toml_value(pantograph.static_force)}")
    if uncertainty is not None:
        tab = uncertainty.table()
        lines += ["", "[uncertainty]", f"parameters = {_toml_value(tab['parameters'])}",
                  "log_covariance = ["]
        lines += [f"  {_toml_value(row)}," for row in tab["log_covariance"]]
        lines.append("]")
    return "\n".join(lines) + "\n"
