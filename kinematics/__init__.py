"""The equivalent robot and its pouch motors: Pinocchio chain, URDF, meshes, viewer, dynamics,
estimation, control and simulation."""
