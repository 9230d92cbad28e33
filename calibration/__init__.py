"""Identification of a pantograph from a rig test, and the uncertainty it leaves.

Layering: imports ``plant`` (and may import ``estimators``), never ``studies``;
the CLI (``pantobench calibrate``) and ``pantobench estimate`` import it.

* :mod:`calibration.frf` — measured frequency responses of a periodic rig test,
  with the noise covariance of every line from the period-to-period scatter;
* :mod:`calibration.model` — the model's frequency responses: the chain, the
  accelerometers' anti-alias filter and the load cell's conditioning filter;
* :mod:`calibration.identify` — the weighted (errors-in-variables) fit, its
  covariance and the Fisher-information identifiability check;
* :mod:`calibration.uncertainty` — the ``[uncertainty]`` table of a pantograph
  TOML: parsing, writing and drawing models from it;
* :mod:`calibration.page` — the self-contained HTML page of a calibration.
"""

from pantobench.calibration.identify import Calibration, identify
from pantobench.calibration.uncertainty import ModelUncertainty

__all__ = ["Calibration", "ModelUncertainty", "identify"]
