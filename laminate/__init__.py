"""laminate: pouch-motor laminate linkages from one YAML file.

Data flows one way: YAML -> validated spec (:mod:`laminate.spec`) -> geometry
(:mod:`laminate.geometry`) -> cut files (:mod:`export`) or chain -> simulation
(:mod:`kinematics`). Only :mod:`laminate.cli` ties them together.
"""

__version__ = "0.1.0"
