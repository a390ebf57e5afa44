//! What a person looks at: learning curves ([`plots`]), the tube as an SVG
//! ([`picture`]), the spatiotemporal map of an episode ([`map`]), the ParaView series ([`vtk`], written by [`vtu`]) and
//! extended-XYZ trajectories ([`trajectory`]). Each reads the plant or the
//! curves and writes files; nothing here feeds back into a run. [`profile`]: a seed study's
//! performance profile.

pub mod map;
pub mod picture;
pub mod plots;
pub mod profile;
pub mod trajectory;
pub mod vtk;
pub mod vtu;
