"""The design file's model: the YAML read with its lines, the validated design, the stack of materials and
laser settings, the hardware, identified values and port choices. Imports nothing else of laminate.
"""
