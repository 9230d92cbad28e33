"""Sensor data-sheet TOML files -> :class:`plant.sensors.Accelerometer`.

The file gives ``rate_hz``, an ``[antialias]`` table (``type``, ``order``,
``cutoff_hz``) and ``noise_rms``, optionally ``quantisation``, ``zero_g_offset``, ``name`` and an
``[ac_coupling]`` table.
"""

from __future__ import annotations

from pathlib import Path

from pantobench.plant.sensors import Accelerometer
from pantobench.plant.validate import InputError
from pantobench.userfiles._checks import _check_keys, _numbers, _read_toml

_SENSOR_REQUIRED = ("rate_hz", "antialias", "noise_rms")
_SENSOR_OPTIONAL = ("quantisation", "zero_g_offset", "name", "ac_coupling")
_ANTIALIAS_KEYS = ("type", "order", "cutoff_hz")
_ANTIALIAS_TYPES = ("butterworth", "none")


def _antialias(table, rate_hz: float, where: str) -> tuple[int, float | None]:
    """``(aa_order, aa_cutoff_hz)`` from the ``[antialias]`` table."""
    if not isinstance(table, dict):
        raise InputError(f"{where}: antialias must be a table ([antialias]), got {table!r}")
    _check_keys(table, ("type",), ("order", "cutoff_hz"), f"{where} [antialias]")
    kind = table["type"]
    if kind not in _ANTIALIAS_TYPES:
        raise InputError(f"{where} [antialias]: type {kind!r} is not modelled; the sensor model "
                         "has a Butterworth anti-alias filter only (type = \"butterworth\", or "
                         "\"none\")")
    order = table.get("order", 0 if kind == "none" else None)
    if kind == "none" or order == 0:
        return 0, None
    if isinstance(order, bool) or not isinstance(order, int) or order < 0:
        raise InputError(f"{where} [antialias]: order must be an integer >= 0, got {order!r}")
    cutoff = table.get("cutoff_hz")
    if cutoff is None:
        raise InputError(f"{where} [antialias]: missing key 'cutoff_hz' (the -3 dB frequency "
                         f"of the filter, below {rate_hz / 2:g} Hz)")
    return order, _numbers(cutoff, "cutoff_hz", f"{where} [antialias]")[0]


def _ac_coupling(table, where: str) -> tuple[int, float | None]:
    """``(ac_order, ac_corner_hz)`` from the optional ``[ac_coupling]`` table (IEPE sensors)."""
    if not isinstance(table, dict):
        raise InputError(f"{where}: ac_coupling must be a table ([ac_coupling]), got {table!r}")
    _check_keys(table, ("order", "corner_hz"), (), f"{where} [ac_coupling]")
    order = table["order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise InputError(f"{where} [ac_coupling]: order must be an integer >= 1, got {order!r}")
    return order, _numbers(table["corner_hz"], "corner_hz", f"{where} [ac_coupling]")[0]


def load_sensor(path) -> Accelerometer:
    """Read an accelerometer data sheet from a TOML file.

    Parameters
    ----------
    path : str or Path
        TOML file with ``rate_hz``; an ``[antialias]`` table with ``type``
        (``"butterworth"``, the only filter the sensor model has, or
        ``"none"``), ``order`` (0 for none) and ``cutoff_hz``; ``noise_rms``
        (m/s², one value or one per channel, frame then head); optional
        ``quantisation`` (m/s²), ``zero_g_offset`` (m/s², the zero-g offset
        bound the data sheet states, e.g. 0.5 for ±50 mg; 0, the default,
        for a sensor without offset or a record de-biased at standstill)
        and ``name``; an optional ``[ac_coupling]``
        table (IEPE sensors: the Butterworth high-pass of their electronics)
        with ``order`` and ``corner_hz``. Bias is not a data-sheet value and
        is not accepted.

    Returns
    -------
    plant.sensors.Accelerometer
        Bias 0: estimators are told only what a data sheet states.
    """
    path = Path(path)
    where = str(path)
    table = _read_toml(path, "sensor")
    if "bias" in table or "bias_walk" in table:
        raise InputError(f"{where}: bias is not a data-sheet value (no estimator may rely on "
                         "one unit's offset); remove it")
    _check_keys(table, _SENSOR_REQUIRED, _SENSOR_OPTIONAL, where)
    rate = _numbers(table["rate_hz"], "rate_hz", where)
    if len(rate) != 1:
        raise InputError(f"{where}: rate_hz must be one number, got {table['rate_hz']!r}")
    order, cutoff = _antialias(table["antialias"], rate[0], where)
    noise = _numbers(table["noise_rms"], "noise_rms", where)
    if len(noise) not in (1, 2):
        raise InputError(f"{where}: noise_rms must be one value or two (frame, head), "
                         f"got {table['noise_rms']!r}")
    quant = table.get("quantisation")
    spec = _numbers(table.get("zero_g_offset", 0.0), "zero_g_offset", where)
    if len(spec) != 1:
        raise InputError(f"{where}: zero_g_offset must be one number (m/s²), "
                         f"got {table['zero_g_offset']!r}")
    ac = _ac_coupling(table["ac_coupling"], where) if "ac_coupling" in table else (0, None)
    try:
        return Accelerometer(
            rate_hz=rate[0], aa_order=order, aa_cutoff_hz=cutoff,
            ac_order=ac[0], ac_corner_hz=ac[1],
            noise_rms=noise[0] if len(noise) == 1 else noise, zero_g_offset=spec[0],
            quantisation=None if quant is None else _numbers(quant, "quantisation", where)[0])
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None

