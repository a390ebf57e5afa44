//! ParaView output: an episode as a `.pvd` time series of VTK XML
//! unstructured grids (`.vtu`, written by [`super::vtu`]), one per written step.
//!
//! Each grid holds the membrane as a surface mesh and the bolus as one vertex
//! cell. The quads join neighbouring particles of neighbouring rings; around
//! the circumference the mesh is closed (particle `n-1` joins particle 0),
//! along z it is open: the tube is periodic in z, but the band between the
//! last ring and the first would span the whole tube in the unwrapped
//! coordinates, so it is left out. The bolus's z is wrapped into the period.

use super::vtu::{Array, CellType, Grid, Values};
use crate::output::{write_atomic, OutputError};
use controller::ActuatorWord;
use plant::Oesophagus;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The name of the collection file in the output directory.
pub const SERIES_FILE: &str = "episode.pvd";

/// The per-point arrays of every grid.
pub const POINT_ARRAYS: [&str; 5] = ["ring", "contracting", "displacement", "radius", "velocity"];

/// A `.pvd` series being written into one directory.
pub struct VtkSeries {
    dir: PathBuf,
    /// (time, file name) of each grid written so far.
    frames: Vec<(f64, String)>,
}

impl VtkSeries {
    /// Creates `dir` if missing; nothing is written until the first frame.
    pub fn create(dir: &Path) -> Result<VtkSeries, OutputError> {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        Ok(VtkSeries { dir: dir.to_path_buf(), frames: Vec::new() })
    }

    /// Writes the plant now as the next `.vtu` file of the series.
    pub fn write_frame(&mut self, plant: &Oesophagus, word: ActuatorWord) -> Result<(), OutputError> {
        let name = format!("frame_{:06}.vtu", plant.steps_done());
        let path = self.dir.join(&name);
        write_atomic(&path, grid(plant, word).to_xml().as_bytes())?;
        self.frames.push((plant.time(), name));
        Ok(())
    }

    /// Writes the collection file that lists the grids with their times; returns its path.
    pub fn finish(self) -> Result<PathBuf, OutputError> {
        let mut xml = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (time, file) in &self.frames {
            let _ = writeln!(xml, "    <DataSet timestep=\"{time}\" part=\"0\" file=\"{file}\"/>");
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        let path = self.dir.join(SERIES_FILE);
        write_atomic(&path, xml.as_bytes())?;
        Ok(path)
    }
}

/// Indices of the membrane quads: particle `j` and `j+1` (mod n) of ring `k` and `k+1`.
pub fn membrane_quads(rings: usize, per_ring: usize) -> Vec<[u64; 4]> {
    let at = |k: usize, j: usize| (k * per_ring + j % per_ring) as u64;
    (0..rings.saturating_sub(1))
        .flat_map(|k| (0..per_ring).map(move |j| [at(k, j), at(k, j + 1), at(k + 1, j + 1), at(k + 1, j)]))
        .collect()
}

/// The plant now as one unstructured grid: the membrane's points then every
/// bead of every bolus (one vertex cell each; one for the paper's bolus).
pub fn grid(plant: &Oesophagus, word: ActuatorWord) -> Grid {
    let scene = plant.scene();
    let n = scene.particles_per_ring as usize;
    let x = plant.membrane_positions();
    let v = plant.membrane_velocities();
    let rest = plant.anchors();
    let beads = plant.beads();
    // Where each bead started on the axis (its displacement is from there).
    let starts: Vec<f64> =
        scene.boluses().iter().flat_map(|b| (0..b.beads).map(move |j| b.bead_z0(j))).collect();
    let count = x.len() + beads.len();

    let mut points = Vec::with_capacity(3 * count);
    let (mut ring, mut contracting) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let (mut displacement, mut radius, mut velocity) =
        (Vec::with_capacity(3 * count), Vec::with_capacity(count), Vec::with_capacity(3 * count));
    for (i, (p, u)) in x.iter().zip(&v).enumerate() {
        let k = (i / n.max(1)) as u32;
        points.extend([p.x, p.y, p.z]);
        ring.push(k as i32);
        contracting.push(i32::from(word.contracts(k)));
        let d = rest.get(i).map_or(Vector::zeros(), |r| p - r);
        displacement.extend([d.x, d.y, d.z]);
        radius.push(0.5 * scene.thickness);
        velocity.extend([u.x, u.y, u.z]);
    }
    for (bead, &z0) in beads.iter().zip(&starts) {
        let (b, u) = (bead.position, bead.velocity);
        points.extend([b.x, b.y, b.z.rem_euclid(scene.length)]);
        ring.push(-1);
        contracting.push(0);
        let d = b - Vector::new(b.x, b.y, z0);
        displacement.extend([d.x, d.y, d.z]);
        radius.push(0.5 * bead.diameter);
        velocity.extend([u.x, u.y, u.z]);
    }

    let quads = membrane_quads(scene.rings as usize, n);
    let mut connectivity: Vec<u64> = quads.iter().flatten().copied().collect();
    let quad_ends = connectivity.len() as u64;
    connectivity.extend((0..beads.len() as u64).map(|b| x.len() as u64 + b));
    let offsets: Vec<u64> = (1..=quads.len() as u64)
        .map(|c| 4 * c)
        .chain((1..=beads.len() as u64).map(|b| quad_ends + b))
        .collect();
    let mut types = vec![CellType::Quad; quads.len()];
    types.extend(std::iter::repeat_n(CellType::Vertex, beads.len()));
    // 0 = membrane quad, 1 = a bead of a bolus, so a threshold filter shows either.
    let mut kind = vec![0i32; quads.len()];
    kind.extend(std::iter::repeat_n(1, beads.len()));

    Grid {
        points,
        connectivity,
        offsets,
        types,
        point_data: vec![
            Array::scalars(POINT_ARRAYS[0], Values::Int32(ring)),
            Array::scalars(POINT_ARRAYS[1], Values::Int32(contracting)),
            Array::vectors(POINT_ARRAYS[2], displacement),
            Array::scalars(POINT_ARRAYS[3], Values::Float64(radius)),
            Array::vectors(POINT_ARRAYS[4], velocity),
        ],
        cell_data: vec![Array::scalars("kind", Values::Int32(kind))],
    }
}

type Vector = plant::Vector3<f64>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_close_the_circumference_and_leave_the_z_seam_open() {
        let quads = membrane_quads(3, 4);
        assert_eq!(quads.len(), 2 * 4);
        assert_eq!(quads[0], [0, 1, 5, 4]);
        assert_eq!(quads[3], [3, 0, 4, 7], "particle n-1 joins particle 0");
        assert!(quads.iter().flatten().all(|&i| i < 12));
        assert!(
            !quads.iter().any(|q| q.contains(&0) && q.contains(&8)),
            "no band from the last ring to the first"
        );
        assert!(membrane_quads(1, 4).is_empty());
    }
}
