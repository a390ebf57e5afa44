//! LAMMPS export of a scene (data file + input deck) for the independent check of the physics.
