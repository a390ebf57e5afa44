//! The state of the membrane and the bolus: structure-of-arrays columns, so
//! the per-particle loops vectorize, and the helpers every pass over them
//! shares (one call per axis; accumulators in lanes).

use nalgebra::Vector3;

/// Accumulator lanes for the vectorized maxima and sums.
pub(super) const LANES: usize = 4;

/// One component of a per-particle vector quantity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Axis {
    X,
    Y,
    Z,
}

/// Calls `each` for x, y and z, in that order (every sum over the axes keeps it).
#[inline(always)]
pub(super) fn per_axis(mut each: impl FnMut(Axis)) {
    each(Axis::X);
    each(Axis::Y);
    each(Axis::Z);
}

/// Three components of a per-particle vector quantity, stored as separate
/// arrays so the per-particle loops vectorize. Particle j of ring k is index
/// `k * n + j`.
#[derive(Debug, Default)]
pub(super) struct Columns {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

clone_by_field!(Columns { x, y, z });

impl Columns {
    pub fn from_vectors(v: &[Vector3<f64>]) -> Columns {
        Columns {
            x: v.iter().map(|p| p.x).collect(),
            y: v.iter().map(|p| p.y).collect(),
            z: v.iter().map(|p| p.z).collect(),
        }
    }

    pub fn zeros(count: usize) -> Columns {
        Columns { x: vec![0.0; count], y: vec![0.0; count], z: vec![0.0; count] }
    }

    pub fn to_vectors(&self) -> Vec<Vector3<f64>> {
        self.x.iter().zip(&self.y).zip(&self.z).map(|((&x, &y), &z)| Vector3::new(x, y, z)).collect()
    }

    pub fn get(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.x[i], self.y[i], self.z[i])
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
}

impl std::ops::Index<Axis> for Columns {
    type Output = [f64];
    #[inline(always)]
    fn index(&self, axis: Axis) -> &[f64] {
        match axis {
            Axis::X => &self.x,
            Axis::Y => &self.y,
            Axis::Z => &self.z,
        }
    }
}

impl std::ops::IndexMut<Axis> for Columns {
    #[inline(always)]
    fn index_mut(&mut self, axis: Axis) -> &mut [f64] {
        match axis {
            Axis::X => &mut self.x,
            Axis::Y => &mut self.y,
            Axis::Z => &mut self.z,
        }
    }
}

/// One rigid sphere's kinematic state.
#[derive(Clone, Copy, Debug)]
pub(super) struct Body {
    pub x: Vector3<f64>,
    pub v: Vector3<f64>,
    pub f: Vector3<f64>,
}

/// Running maxima in [`LANES`] lanes: a single running maximum is a
/// reduction the compiler keeps scalar, lane-wise maxima vectorize. Starts
/// at 0 (every quantity maximized is a square).
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneMax([f64; LANES]);

impl LaneMax {
    #[inline(always)]
    pub fn new() -> LaneMax {
        LaneMax([0.0; LANES])
    }

    #[inline(always)]
    pub fn put(&mut self, lane: usize, value: f64) {
        self.0[lane] = if value > self.0[lane] { value } else { self.0[lane] };
    }

    #[inline(always)]
    pub fn value(self) -> f64 {
        self.0.iter().fold(0.0, |a, &b| if b > a { b } else { a })
    }
}

/// Sums in [`LANES`] lanes, added up lane 0 first: lane l of a column takes
/// elements l, l + LANES, ..., the remainder goes to lane 0.
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneSum([f64; LANES]);

impl LaneSum {
    #[inline(always)]
    pub fn new() -> LaneSum {
        LaneSum([0.0; LANES])
    }

    /// The sums of lanes already summed elsewhere (a kernel's vector).
    #[inline(always)]
    pub fn of(lanes: [f64; LANES]) -> LaneSum {
        LaneSum(lanes)
    }

    #[inline(always)]
    pub fn add(&mut self, lane: usize, value: f64) {
        self.0[lane] += value;
    }

    #[inline(always)]
    pub fn value(self) -> f64 {
        self.0.iter().sum::<f64>()
    }
}

/// The largest value of `values` (0 if none is above 0), in lanes.
#[inline(always)]
pub(super) fn largest(values: &[f64]) -> f64 {
    let mut lanes = LaneMax::new();
    let chunks = values.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, &v) in c.iter().enumerate() {
            lanes.put(l, v);
        }
    }
    for &v in rest {
        lanes.put(0, v);
    }
    lanes.value()
}

/// The largest square of `values` (0 if there is none), in lanes.
#[inline(always)]
pub(super) fn largest_square(values: &[f64]) -> f64 {
    let mut lanes = LaneMax::new();
    let (chunks, rest) = values.as_chunks::<LANES>();
    for c in chunks {
        for (l, &v) in c.iter().enumerate() {
            lanes.put(l, v * v);
        }
    }
    for &v in rest {
        lanes.put(0, v * v);
    }
    lanes.value()
}
