"""The shared plant: pantograph models, the catenary, the coupled run, the accelerometers.

Data flows plant -> estimators -> studies, never back.

Modules, each with one job (imports point down this list's dependencies, no
cycles; ``tests/test_plant_structure.py`` checks it):

* ``pantograph`` - lumped-mass chain, presets, state space, force replay;
* ``catenary`` - geometry, properties and presets of the line; its FE model
  is ``beam`` (element matrices), ``mesh`` (nodes, dofs, assembled K and M)
  and ``statics`` (static state under gravity);
* ``newmark`` - the integration rule; ``solver`` - the interface every
  catenary solver offers the time loop (and the call order it relies on);
  ``fe`` - the FE oracle; ``modal`` - the modal model (compiled loop in
  ``_modal_kernel``);
* ``coupled`` - the run driver (:func:`plant.coupled.run`), producing a
  ``record.RunRecord``;
* ``sensors`` - accelerometers; ``drive`` - what an estimator gets (replay or
  coupled, optionally switched on mid-run);
* ``statistics`` - EN 50317 figures of a force; ``validation`` - the EN 50318
  reference case (``pantobench validate en50318``);
* ``validate`` (input checks for every layer, ``InputError``), ``_io`` (atomic writes).
"""

from pantobench.plant.catenary import Catenary, Wire
from pantobench.plant.pantograph import Pantograph, preset_names
from pantobench.plant.sensors import Accelerometer, SensorRecord

__all__ = ["Accelerometer", "Catenary", "Pantograph", "SensorRecord", "Wire", "preset_names"]
