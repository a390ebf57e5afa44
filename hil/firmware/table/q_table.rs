// Q-table exported by `peristalsis train`: configuration `invariant`, seed 1.
// State shared on 20 rings; values are I8F24 bits (value = bits / 2^24).
// Include it in a crate that depends on `controller`:
//     include!("q_table.rs");
//     let ctl = controller::Controller::new(space().unwrap(), TABLE);

/// Rings on the tube.
pub const RINGS: u32 = 20;
/// Dwell bucket edges of the state space (steps).
pub const DWELL_EDGES: [u16; 0] = [];
/// Table rows: one per state.
pub const STATES: usize = 2;
/// Row names, in row order.
pub const STATE_NAMES: [&str; STATES] = [
    "any ring",
    "none",
];
/// The greedy window of each row in the paper's notation (a(i-2)..a(i+2)).
pub const POLICY: [&str; STATES] = [
    "11000",
    "00000",
];
/// The fixed-point values, raw I8F24 bits, `Q_BITS[state][window index]`.
pub const Q_BITS: [[i32; 32]; STATES] = [
    [24196277, 26013613, 23530452, 39542253, 24885634, 23531750, 31225402, 27789058, 28611566, 23530563, 29068934, 28678980, 30995840, 27943813, 23905324, 23597496, 25644593, 25161468, 29583754, 28548513, 23633177, 27347327, 23531444, 23532302, 24064172, 26072139, 25786608, 25572241, 25344338, 25100306, 25774822, 23541812], // any ring
    [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], // none
];
/// The table, greedy cache computed at compile time.
pub const TABLE: controller::QTable<controller::I8F24, STATES> = controller::QTable::from_bits(&Q_BITS);
/// The state space the table was trained on.
pub const fn space() -> Option<controller::StateSpace> {
    controller::StateSpace::shared(RINGS, &DWELL_EDGES)
}
