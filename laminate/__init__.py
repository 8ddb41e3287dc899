"""laminate: pouch-motor laminate linkages from one YAML file.

Data flows one way: YAML -> validated spec (:mod:`laminate.design.spec`) -> geometry
(:mod:`laminate.layout.layers.paths`) -> cut files (:mod:`export`) or chain -> simulation
(:mod:`kinematics`). Only the app layer, :mod:`laminate.app.cli` and :mod:`laminate.app.pipeline`, ties
them together (the import contracts of ``pyproject.toml``).
"""

__version__ = "0.1.0"
