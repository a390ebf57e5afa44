// Q-table exported by `peristalsis train`: configuration `local+custom`, seed 1.
// State side:2,8 on 20 rings; values are I8F24 bits (value = bits / 2^24).
// Include it in a crate that depends on `controller`:
//     include!("q_table.rs");
//     let nodes = controller::NodePolicy::<STATES, 128>::from_table(nodes().unwrap(), &TABLE);

/// Rings on the tube.
pub const RINGS: u32 = 20;
/// Dwell bucket edges of the state space (steps).
pub const DWELL_EDGES: [u16; 2] = [2, 8];
/// Table rows: one per state.
pub const STATES: usize = 187;
/// Row names, in row order.
pub const STATE_NAMES: [&str; STATES] = [
    "reach 10000 dwell 0 behind",
    "reach 10000 dwell 1 behind",
    "reach 10000 dwell 2 behind",
    "reach 10000 dwell 0 ahead",
    "reach 10000 dwell 1 ahead",
    "reach 10000 dwell 2 ahead",
    "reach 01000 dwell 0 behind",
    "reach 01000 dwell 1 behind",
    "reach 01000 dwell 2 behind",
    "reach 01000 dwell 0 ahead",
    "reach 01000 dwell 1 ahead",
    "reach 01000 dwell 2 ahead",
    "reach 11000 dwell 0 behind",
    "reach 11000 dwell 1 behind",
    "reach 11000 dwell 2 behind",
    "reach 11000 dwell 0 ahead",
    "reach 11000 dwell 1 ahead",
    "reach 11000 dwell 2 ahead",
    "reach 00100 dwell 0 behind",
    "reach 00100 dwell 1 behind",
    "reach 00100 dwell 2 behind",
    "reach 00100 dwell 0 ahead",
    "reach 00100 dwell 1 ahead",
    "reach 00100 dwell 2 ahead",
    "reach 10100 dwell 0 behind",
    "reach 10100 dwell 1 behind",
    "reach 10100 dwell 2 behind",
    "reach 10100 dwell 0 ahead",
    "reach 10100 dwell 1 ahead",
    "reach 10100 dwell 2 ahead",
    "reach 01100 dwell 0 behind",
    "reach 01100 dwell 1 behind",
    "reach 01100 dwell 2 behind",
    "reach 01100 dwell 0 ahead",
    "reach 01100 dwell 1 ahead",
    "reach 01100 dwell 2 ahead",
    "reach 11100 dwell 0 behind",
    "reach 11100 dwell 1 behind",
    "reach 11100 dwell 2 behind",
    "reach 11100 dwell 0 ahead",
    "reach 11100 dwell 1 ahead",
    "reach 11100 dwell 2 ahead",
    "reach 00010 dwell 0 behind",
    "reach 00010 dwell 1 behind",
    "reach 00010 dwell 2 behind",
    "reach 00010 dwell 0 ahead",
    "reach 00010 dwell 1 ahead",
    "reach 00010 dwell 2 ahead",
    "reach 10010 dwell 0 behind",
    "reach 10010 dwell 1 behind",
    "reach 10010 dwell 2 behind",
    "reach 10010 dwell 0 ahead",
    "reach 10010 dwell 1 ahead",
    "reach 10010 dwell 2 ahead",
    "reach 01010 dwell 0 behind",
    "reach 01010 dwell 1 behind",
    "reach 01010 dwell 2 behind",
    "reach 01010 dwell 0 ahead",
    "reach 01010 dwell 1 ahead",
    "reach 01010 dwell 2 ahead",
    "reach 11010 dwell 0 behind",
    "reach 11010 dwell 1 behind",
    "reach 11010 dwell 2 behind",
    "reach 11010 dwell 0 ahead",
    "reach 11010 dwell 1 ahead",
    "reach 11010 dwell 2 ahead",
    "reach 00110 dwell 0 behind",
    "reach 00110 dwell 1 behind",
    "reach 00110 dwell 2 behind",
    "reach 00110 dwell 0 ahead",
    "reach 00110 dwell 1 ahead",
    "reach 00110 dwell 2 ahead",
    "reach 10110 dwell 0 behind",
    "reach 10110 dwell 1 behind",
    "reach 10110 dwell 2 behind",
    "reach 10110 dwell 0 ahead",
    "reach 10110 dwell 1 ahead",
    "reach 10110 dwell 2 ahead",
    "reach 01110 dwell 0 behind",
    "reach 01110 dwell 1 behind",
    "reach 01110 dwell 2 behind",
    "reach 01110 dwell 0 ahead",
    "reach 01110 dwell 1 ahead",
    "reach 01110 dwell 2 ahead",
    "reach 11110 dwell 0 behind",
    "reach 11110 dwell 1 behind",
    "reach 11110 dwell 2 behind",
    "reach 11110 dwell 0 ahead",
    "reach 11110 dwell 1 ahead",
    "reach 11110 dwell 2 ahead",
    "reach 00001 dwell 0 behind",
    "reach 00001 dwell 1 behind",
    "reach 00001 dwell 2 behind",
    "reach 00001 dwell 0 ahead",
    "reach 00001 dwell 1 ahead",
    "reach 00001 dwell 2 ahead",
    "reach 10001 dwell 0 behind",
    "reach 10001 dwell 1 behind",
    "reach 10001 dwell 2 behind",
    "reach 10001 dwell 0 ahead",
    "reach 10001 dwell 1 ahead",
    "reach 10001 dwell 2 ahead",
    "reach 01001 dwell 0 behind",
    "reach 01001 dwell 1 behind",
    "reach 01001 dwell 2 behind",
    "reach 01001 dwell 0 ahead",
    "reach 01001 dwell 1 ahead",
    "reach 01001 dwell 2 ahead",
    "reach 11001 dwell 0 behind",
    "reach 11001 dwell 1 behind",
    "reach 11001 dwell 2 behind",
    "reach 11001 dwell 0 ahead",
    "reach 11001 dwell 1 ahead",
    "reach 11001 dwell 2 ahead",
    "reach 00101 dwell 0 behind",
    "reach 00101 dwell 1 behind",
    "reach 00101 dwell 2 behind",
    "reach 00101 dwell 0 ahead",
    "reach 00101 dwell 1 ahead",
    "reach 00101 dwell 2 ahead",
    "reach 10101 dwell 0 behind",
    "reach 10101 dwell 1 behind",
    "reach 10101 dwell 2 behind",
    "reach 10101 dwell 0 ahead",
    "reach 10101 dwell 1 ahead",
    "reach 10101 dwell 2 ahead",
    "reach 01101 dwell 0 behind",
    "reach 01101 dwell 1 behind",
    "reach 01101 dwell 2 behind",
    "reach 01101 dwell 0 ahead",
    "reach 01101 dwell 1 ahead",
    "reach 01101 dwell 2 ahead",
    "reach 11101 dwell 0 behind",
    "reach 11101 dwell 1 behind",
    "reach 11101 dwell 2 behind",
    "reach 11101 dwell 0 ahead",
    "reach 11101 dwell 1 ahead",
    "reach 11101 dwell 2 ahead",
    "reach 00011 dwell 0 behind",
    "reach 00011 dwell 1 behind",
    "reach 00011 dwell 2 behind",
    "reach 00011 dwell 0 ahead",
    "reach 00011 dwell 1 ahead",
    "reach 00011 dwell 2 ahead",
    "reach 10011 dwell 0 behind",
    "reach 10011 dwell 1 behind",
    "reach 10011 dwell 2 behind",
    "reach 10011 dwell 0 ahead",
    "reach 10011 dwell 1 ahead",
    "reach 10011 dwell 2 ahead",
    "reach 01011 dwell 0 behind",
    "reach 01011 dwell 1 behind",
    "reach 01011 dwell 2 behind",
    "reach 01011 dwell 0 ahead",
    "reach 01011 dwell 1 ahead",
    "reach 01011 dwell 2 ahead",
    "reach 11011 dwell 0 behind",
    "reach 11011 dwell 1 behind",
    "reach 11011 dwell 2 behind",
    "reach 11011 dwell 0 ahead",
    "reach 11011 dwell 1 ahead",
    "reach 11011 dwell 2 ahead",
    "reach 00111 dwell 0 behind",
    "reach 00111 dwell 1 behind",
    "reach 00111 dwell 2 behind",
    "reach 00111 dwell 0 ahead",
    "reach 00111 dwell 1 ahead",
    "reach 00111 dwell 2 ahead",
    "reach 10111 dwell 0 behind",
    "reach 10111 dwell 1 behind",
    "reach 10111 dwell 2 behind",
    "reach 10111 dwell 0 ahead",
    "reach 10111 dwell 1 ahead",
    "reach 10111 dwell 2 ahead",
    "reach 01111 dwell 0 behind",
    "reach 01111 dwell 1 behind",
    "reach 01111 dwell 2 behind",
    "reach 01111 dwell 0 ahead",
    "reach 01111 dwell 1 ahead",
    "reach 01111 dwell 2 ahead",
    "reach 11111 dwell 0 behind",
    "reach 11111 dwell 1 behind",
    "reach 11111 dwell 2 behind",
    "reach 11111 dwell 0 ahead",
    "reach 11111 dwell 1 ahead",
    "reach 11111 dwell 2 ahead",
    "none",
];
/// The rows by the dwell range they cover (consecutive steps the ring has fired, 1 on the first).
pub const STATE_LABELS: [&str; STATES] = [
    "reach 10000 dwell 1 behind",
    "reach 10000 dwell 2-7 behind",
    "reach 10000 dwell 8+ behind",
    "reach 10000 dwell 1 ahead",
    "reach 10000 dwell 2-7 ahead",
    "reach 10000 dwell 8+ ahead",
    "reach 01000 dwell 1 behind",
    "reach 01000 dwell 2-7 behind",
    "reach 01000 dwell 8+ behind",
    "reach 01000 dwell 1 ahead",
    "reach 01000 dwell 2-7 ahead",
    "reach 01000 dwell 8+ ahead",
    "reach 11000 dwell 1 behind",
    "reach 11000 dwell 2-7 behind",
    "reach 11000 dwell 8+ behind",
    "reach 11000 dwell 1 ahead",
    "reach 11000 dwell 2-7 ahead",
    "reach 11000 dwell 8+ ahead",
    "reach 00100 dwell 1 behind",
    "reach 00100 dwell 2-7 behind",
    "reach 00100 dwell 8+ behind",
    "reach 00100 dwell 1 ahead",
    "reach 00100 dwell 2-7 ahead",
    "reach 00100 dwell 8+ ahead",
    "reach 10100 dwell 1 behind",
    "reach 10100 dwell 2-7 behind",
    "reach 10100 dwell 8+ behind",
    "reach 10100 dwell 1 ahead",
    "reach 10100 dwell 2-7 ahead",
    "reach 10100 dwell 8+ ahead",
    "reach 01100 dwell 1 behind",
    "reach 01100 dwell 2-7 behind",
    "reach 01100 dwell 8+ behind",
    "reach 01100 dwell 1 ahead",
    "reach 01100 dwell 2-7 ahead",
    "reach 01100 dwell 8+ ahead",
    "reach 11100 dwell 1 behind",
    "reach 11100 dwell 2-7 behind",
    "reach 11100 dwell 8+ behind",
    "reach 11100 dwell 1 ahead",
    "reach 11100 dwell 2-7 ahead",
    "reach 11100 dwell 8+ ahead",
    "reach 00010 dwell 1 behind",
    "reach 00010 dwell 2-7 behind",
    "reach 00010 dwell 8+ behind",
    "reach 00010 dwell 1 ahead",
    "reach 00010 dwell 2-7 ahead",
    "reach 00010 dwell 8+ ahead",
    "reach 10010 dwell 1 behind",
    "reach 10010 dwell 2-7 behind",
    "reach 10010 dwell 8+ behind",
    "reach 10010 dwell 1 ahead",
    "reach 10010 dwell 2-7 ahead",
    "reach 10010 dwell 8+ ahead",
    "reach 01010 dwell 1 behind",
    "reach 01010 dwell 2-7 behind",
    "reach 01010 dwell 8+ behind",
    "reach 01010 dwell 1 ahead",
    "reach 01010 dwell 2-7 ahead",
    "reach 01010 dwell 8+ ahead",
    "reach 11010 dwell 1 behind",
    "reach 11010 dwell 2-7 behind",
    "reach 11010 dwell 8+ behind",
    "reach 11010 dwell 1 ahead",
    "reach 11010 dwell 2-7 ahead",
    "reach 11010 dwell 8+ ahead",
    "reach 00110 dwell 1 behind",
    "reach 00110 dwell 2-7 behind",
    "reach 00110 dwell 8+ behind",
    "reach 00110 dwell 1 ahead",
    "reach 00110 dwell 2-7 ahead",
    "reach 00110 dwell 8+ ahead",
    "reach 10110 dwell 1 behind",
    "reach 10110 dwell 2-7 behind",
    "reach 10110 dwell 8+ behind",
    "reach 10110 dwell 1 ahead",
    "reach 10110 dwell 2-7 ahead",
    "reach 10110 dwell 8+ ahead",
    "reach 01110 dwell 1 behind",
    "reach 01110 dwell 2-7 behind",
    "reach 01110 dwell 8+ behind",
    "reach 01110 dwell 1 ahead",
    "reach 01110 dwell 2-7 ahead",
    "reach 01110 dwell 8+ ahead",
    "reach 11110 dwell 1 behind",
    "reach 11110 dwell 2-7 behind",
    "reach 11110 dwell 8+ behind",
    "reach 11110 dwell 1 ahead",
    "reach 11110 dwell 2-7 ahead",
    "reach 11110 dwell 8+ ahead",
    "reach 00001 dwell 1 behind",
    "reach 00001 dwell 2-7 behind",
    "reach 00001 dwell 8+ behind",
    "reach 00001 dwell 1 ahead",
    "reach 00001 dwell 2-7 ahead",
    "reach 00001 dwell 8+ ahead",
    "reach 10001 dwell 1 behind",
    "reach 10001 dwell 2-7 behind",
    "reach 10001 dwell 8+ behind",
    "reach 10001 dwell 1 ahead",
    "reach 10001 dwell 2-7 ahead",
    "reach 10001 dwell 8+ ahead",
    "reach 01001 dwell 1 behind",
    "reach 01001 dwell 2-7 behind",
    "reach 01001 dwell 8+ behind",
    "reach 01001 dwell 1 ahead",
    "reach 01001 dwell 2-7 ahead",
    "reach 01001 dwell 8+ ahead",
    "reach 11001 dwell 1 behind",
    "reach 11001 dwell 2-7 behind",
    "reach 11001 dwell 8+ behind",
    "reach 11001 dwell 1 ahead",
    "reach 11001 dwell 2-7 ahead",
    "reach 11001 dwell 8+ ahead",
    "reach 00101 dwell 1 behind",
    "reach 00101 dwell 2-7 behind",
    "reach 00101 dwell 8+ behind",
    "reach 00101 dwell 1 ahead",
    "reach 00101 dwell 2-7 ahead",
    "reach 00101 dwell 8+ ahead",
    "reach 10101 dwell 1 behind",
    "reach 10101 dwell 2-7 behind",
    "reach 10101 dwell 8+ behind",
    "reach 10101 dwell 1 ahead",
    "reach 10101 dwell 2-7 ahead",
    "reach 10101 dwell 8+ ahead",
    "reach 01101 dwell 1 behind",
    "reach 01101 dwell 2-7 behind",
    "reach 01101 dwell 8+ behind",
    "reach 01101 dwell 1 ahead",
    "reach 01101 dwell 2-7 ahead",
    "reach 01101 dwell 8+ ahead",
    "reach 11101 dwell 1 behind",
    "reach 11101 dwell 2-7 behind",
    "reach 11101 dwell 8+ behind",
    "reach 11101 dwell 1 ahead",
    "reach 11101 dwell 2-7 ahead",
    "reach 11101 dwell 8+ ahead",
    "reach 00011 dwell 1 behind",
    "reach 00011 dwell 2-7 behind",
    "reach 00011 dwell 8+ behind",
    "reach 00011 dwell 1 ahead",
    "reach 00011 dwell 2-7 ahead",
    "reach 00011 dwell 8+ ahead",
    "reach 10011 dwell 1 behind",
    "reach 10011 dwell 2-7 behind",
    "reach 10011 dwell 8+ behind",
    "reach 10011 dwell 1 ahead",
    "reach 10011 dwell 2-7 ahead",
    "reach 10011 dwell 8+ ahead",
    "reach 01011 dwell 1 behind",
    "reach 01011 dwell 2-7 behind",
    "reach 01011 dwell 8+ behind",
    "reach 01011 dwell 1 ahead",
    "reach 01011 dwell 2-7 ahead",
    "reach 01011 dwell 8+ ahead",
    "reach 11011 dwell 1 behind",
    "reach 11011 dwell 2-7 behind",
    "reach 11011 dwell 8+ behind",
    "reach 11011 dwell 1 ahead",
    "reach 11011 dwell 2-7 ahead",
    "reach 11011 dwell 8+ ahead",
    "reach 00111 dwell 1 behind",
    "reach 00111 dwell 2-7 behind",
    "reach 00111 dwell 8+ behind",
    "reach 00111 dwell 1 ahead",
    "reach 00111 dwell 2-7 ahead",
    "reach 00111 dwell 8+ ahead",
    "reach 10111 dwell 1 behind",
    "reach 10111 dwell 2-7 behind",
    "reach 10111 dwell 8+ behind",
    "reach 10111 dwell 1 ahead",
    "reach 10111 dwell 2-7 ahead",
    "reach 10111 dwell 8+ ahead",
    "reach 01111 dwell 1 behind",
    "reach 01111 dwell 2-7 behind",
    "reach 01111 dwell 8+ behind",
    "reach 01111 dwell 1 ahead",
    "reach 01111 dwell 2-7 ahead",
    "reach 01111 dwell 8+ ahead",
    "reach 11111 dwell 1 behind",
    "reach 11111 dwell 2-7 behind",
    "reach 11111 dwell 8+ behind",
    "reach 11111 dwell 1 ahead",
    "reach 11111 dwell 2-7 ahead",
    "reach 11111 dwell 8+ ahead",
    "none",
];
/// The greedy muscle of each node row (every ring runs this table).
pub const POLICY: [&str; STATES] = [
    "relax", // reach 10000 dwell 1 behind
    "relax", // reach 10000 dwell 2-7 behind
    "relax", // reach 10000 dwell 8+ behind
    "relax", // reach 10000 dwell 1 ahead
    "contract", // reach 10000 dwell 2-7 ahead
    "relax", // reach 10000 dwell 8+ ahead
    "relax", // reach 01000 dwell 1 behind
    "relax", // reach 01000 dwell 2-7 behind
    "relax", // reach 01000 dwell 8+ behind
    "contract", // reach 01000 dwell 1 ahead
    "relax", // reach 01000 dwell 2-7 ahead
    "relax", // reach 01000 dwell 8+ ahead
    "relax", // reach 11000 dwell 1 behind
    "relax", // reach 11000 dwell 2-7 behind
    "relax", // reach 11000 dwell 8+ behind
    "relax", // reach 11000 dwell 1 ahead
    "relax", // reach 11000 dwell 2-7 ahead
    "relax", // reach 11000 dwell 8+ ahead
    "contract", // reach 00100 dwell 1 behind
    "relax", // reach 00100 dwell 2-7 behind
    "contract", // reach 00100 dwell 8+ behind
    "relax", // reach 00100 dwell 1 ahead
    "contract", // reach 00100 dwell 2-7 ahead
    "contract", // reach 00100 dwell 8+ ahead
    "relax", // reach 10100 dwell 1 behind
    "relax", // reach 10100 dwell 2-7 behind
    "relax", // reach 10100 dwell 8+ behind
    "relax", // reach 10100 dwell 1 ahead
    "relax", // reach 10100 dwell 2-7 ahead
    "relax", // reach 10100 dwell 8+ ahead
    "relax", // reach 01100 dwell 1 behind
    "relax", // reach 01100 dwell 2-7 behind
    "relax", // reach 01100 dwell 8+ behind
    "relax", // reach 01100 dwell 1 ahead
    "relax", // reach 01100 dwell 2-7 ahead
    "relax", // reach 01100 dwell 8+ ahead
    "relax", // reach 11100 dwell 1 behind
    "relax", // reach 11100 dwell 2-7 behind
    "relax", // reach 11100 dwell 8+ behind
    "relax", // reach 11100 dwell 1 ahead
    "relax", // reach 11100 dwell 2-7 ahead
    "relax", // reach 11100 dwell 8+ ahead
    "contract", // reach 00010 dwell 1 behind
    "contract", // reach 00010 dwell 2-7 behind
    "contract", // reach 00010 dwell 8+ behind
    "relax", // reach 00010 dwell 1 ahead
    "relax", // reach 00010 dwell 2-7 ahead
    "contract", // reach 00010 dwell 8+ ahead
    "relax", // reach 10010 dwell 1 behind
    "relax", // reach 10010 dwell 2-7 behind
    "relax", // reach 10010 dwell 8+ behind
    "relax", // reach 10010 dwell 1 ahead
    "relax", // reach 10010 dwell 2-7 ahead
    "relax", // reach 10010 dwell 8+ ahead
    "relax", // reach 01010 dwell 1 behind
    "relax", // reach 01010 dwell 2-7 behind
    "relax", // reach 01010 dwell 8+ behind
    "relax", // reach 01010 dwell 1 ahead
    "relax", // reach 01010 dwell 2-7 ahead
    "relax", // reach 01010 dwell 8+ ahead
    "relax", // reach 11010 dwell 1 behind
    "relax", // reach 11010 dwell 2-7 behind
    "relax", // reach 11010 dwell 8+ behind
    "relax", // reach 11010 dwell 1 ahead
    "relax", // reach 11010 dwell 2-7 ahead
    "relax", // reach 11010 dwell 8+ ahead
    "relax", // reach 00110 dwell 1 behind
    "relax", // reach 00110 dwell 2-7 behind
    "relax", // reach 00110 dwell 8+ behind
    "relax", // reach 00110 dwell 1 ahead
    "relax", // reach 00110 dwell 2-7 ahead
    "relax", // reach 00110 dwell 8+ ahead
    "relax", // reach 10110 dwell 1 behind
    "relax", // reach 10110 dwell 2-7 behind
    "relax", // reach 10110 dwell 8+ behind
    "relax", // reach 10110 dwell 1 ahead
    "relax", // reach 10110 dwell 2-7 ahead
    "relax", // reach 10110 dwell 8+ ahead
    "relax", // reach 01110 dwell 1 behind
    "relax", // reach 01110 dwell 2-7 behind
    "relax", // reach 01110 dwell 8+ behind
    "relax", // reach 01110 dwell 1 ahead
    "relax", // reach 01110 dwell 2-7 ahead
    "relax", // reach 01110 dwell 8+ ahead
    "relax", // reach 11110 dwell 1 behind
    "relax", // reach 11110 dwell 2-7 behind
    "relax", // reach 11110 dwell 8+ behind
    "relax", // reach 11110 dwell 1 ahead
    "relax", // reach 11110 dwell 2-7 ahead
    "relax", // reach 11110 dwell 8+ ahead
    "relax", // reach 00001 dwell 1 behind
    "contract", // reach 00001 dwell 2-7 behind
    "relax", // reach 00001 dwell 8+ behind
    "relax", // reach 00001 dwell 1 ahead
    "relax", // reach 00001 dwell 2-7 ahead
    "contract", // reach 00001 dwell 8+ ahead
    "relax", // reach 10001 dwell 1 behind
    "relax", // reach 10001 dwell 2-7 behind
    "relax", // reach 10001 dwell 8+ behind
    "relax", // reach 10001 dwell 1 ahead
    "relax", // reach 10001 dwell 2-7 ahead
    "relax", // reach 10001 dwell 8+ ahead
    "relax", // reach 01001 dwell 1 behind
    "relax", // reach 01001 dwell 2-7 behind
    "relax", // reach 01001 dwell 8+ behind
    "relax", // reach 01001 dwell 1 ahead
    "relax", // reach 01001 dwell 2-7 ahead
    "relax", // reach 01001 dwell 8+ ahead
    "relax", // reach 11001 dwell 1 behind
    "relax", // reach 11001 dwell 2-7 behind
    "relax", // reach 11001 dwell 8+ behind
    "relax", // reach 11001 dwell 1 ahead
    "relax", // reach 11001 dwell 2-7 ahead
    "relax", // reach 11001 dwell 8+ ahead
    "relax", // reach 00101 dwell 1 behind
    "relax", // reach 00101 dwell 2-7 behind
    "relax", // reach 00101 dwell 8+ behind
    "relax", // reach 00101 dwell 1 ahead
    "relax", // reach 00101 dwell 2-7 ahead
    "relax", // reach 00101 dwell 8+ ahead
    "relax", // reach 10101 dwell 1 behind
    "relax", // reach 10101 dwell 2-7 behind
    "relax", // reach 10101 dwell 8+ behind
    "relax", // reach 10101 dwell 1 ahead
    "relax", // reach 10101 dwell 2-7 ahead
    "relax", // reach 10101 dwell 8+ ahead
    "relax", // reach 01101 dwell 1 behind
    "relax", // reach 01101 dwell 2-7 behind
    "relax", // reach 01101 dwell 8+ behind
    "relax", // reach 01101 dwell 1 ahead
    "relax", // reach 01101 dwell 2-7 ahead
    "relax", // reach 01101 dwell 8+ ahead
    "relax", // reach 11101 dwell 1 behind
    "relax", // reach 11101 dwell 2-7 behind
    "relax", // reach 11101 dwell 8+ behind
    "relax", // reach 11101 dwell 1 ahead
    "relax", // reach 11101 dwell 2-7 ahead
    "relax", // reach 11101 dwell 8+ ahead
    "relax", // reach 00011 dwell 1 behind
    "relax", // reach 00011 dwell 2-7 behind
    "relax", // reach 00011 dwell 8+ behind
    "relax", // reach 00011 dwell 1 ahead
    "relax", // reach 00011 dwell 2-7 ahead
    "relax", // reach 00011 dwell 8+ ahead
    "relax", // reach 10011 dwell 1 behind
    "relax", // reach 10011 dwell 2-7 behind
    "relax", // reach 10011 dwell 8+ behind
    "relax", // reach 10011 dwell 1 ahead
    "relax", // reach 10011 dwell 2-7 ahead
    "relax", // reach 10011 dwell 8+ ahead
    "relax", // reach 01011 dwell 1 behind
    "relax", // reach 01011 dwell 2-7 behind
    "relax", // reach 01011 dwell 8+ behind
    "relax", // reach 01011 dwell 1 ahead
    "relax", // reach 01011 dwell 2-7 ahead
    "relax", // reach 01011 dwell 8+ ahead
    "relax", // reach 11011 dwell 1 behind
    "relax", // reach 11011 dwell 2-7 behind
    "relax", // reach 11011 dwell 8+ behind
    "relax", // reach 11011 dwell 1 ahead
    "relax", // reach 11011 dwell 2-7 ahead
    "relax", // reach 11011 dwell 8+ ahead
    "relax", // reach 00111 dwell 1 behind
    "relax", // reach 00111 dwell 2-7 behind
    "relax", // reach 00111 dwell 8+ behind
    "relax", // reach 00111 dwell 1 ahead
    "relax", // reach 00111 dwell 2-7 ahead
    "relax", // reach 00111 dwell 8+ ahead
    "relax", // reach 10111 dwell 1 behind
    "relax", // reach 10111 dwell 2-7 behind
    "relax", // reach 10111 dwell 8+ behind
    "relax", // reach 10111 dwell 1 ahead
    "relax", // reach 10111 dwell 2-7 ahead
    "relax", // reach 10111 dwell 8+ ahead
    "relax", // reach 01111 dwell 1 behind
    "relax", // reach 01111 dwell 2-7 behind
    "relax", // reach 01111 dwell 8+ behind
    "relax", // reach 01111 dwell 1 ahead
    "relax", // reach 01111 dwell 2-7 ahead
    "relax", // reach 01111 dwell 8+ ahead
    "relax", // reach 11111 dwell 1 behind
    "relax", // reach 11111 dwell 2-7 behind
    "relax", // reach 11111 dwell 8+ behind
    "relax", // reach 11111 dwell 1 ahead
    "relax", // reach 11111 dwell 2-7 ahead
    "relax", // reach 11111 dwell 8+ ahead
    "relax", // none
];
/// The fixed-point values, raw I8F24 bits, `Q_BITS[state][0 relax, 1 contract]`.
pub const Q_BITS: [[i32; 2]; STATES] = [
    [31245201, 25742889], // reach 10000 dwell 1 behind
    [31330061, 24772744], // reach 10000 dwell 2-7 behind
    [30977738, 23672157], // reach 10000 dwell 8+ behind
    [30859003, 22075080], // reach 10000 dwell 1 ahead
    [24994992, 31383874], // reach 10000 dwell 2-7 ahead
    [31848125, 25978626], // reach 10000 dwell 8+ ahead
    [31246657, 25039718], // reach 01000 dwell 1 behind
    [31321838, 25612177], // reach 01000 dwell 2-7 behind
    [30986873, 23718792], // reach 01000 dwell 8+ behind
    [22871216, 30850078], // reach 01000 dwell 1 ahead
    [31400863, 24320025], // reach 01000 dwell 2-7 ahead
    [31859297, 26643323], // reach 01000 dwell 8+ ahead
    [0, 0], // reach 11000 dwell 1 behind
    [0, 0], // reach 11000 dwell 2-7 behind
    [0, 0], // reach 11000 dwell 8+ behind
    [0, 0], // reach 11000 dwell 1 ahead
    [0, 0], // reach 11000 dwell 2-7 ahead
    [0, 0], // reach 11000 dwell 8+ ahead
    [25190891, 31265395], // reach 00100 dwell 1 behind
    [31350091, 24546930], // reach 00100 dwell 2-7 behind
    [24041899, 30997290], // reach 00100 dwell 8+ behind
    [30856362, 22452093], // reach 00100 dwell 1 ahead
    [24631572, 31394193], // reach 00100 dwell 2-7 ahead
    [25175946, 31858656], // reach 00100 dwell 8+ ahead
    [0, 0], // reach 10100 dwell 1 behind
    [0, 0], // reach 10100 dwell 2-7 behind
    [0, 0], // reach 10100 dwell 8+ behind
    [0, 0], // reach 10100 dwell 1 ahead
    [0, 0], // reach 10100 dwell 2-7 ahead
    [0, 0], // reach 10100 dwell 8+ ahead
    [0, 0], // reach 01100 dwell 1 behind
    [0, 0], // reach 01100 dwell 2-7 behind
    [0, 0], // reach 01100 dwell 8+ behind
    [0, 0], // reach 01100 dwell 1 ahead
    [0, 0], // reach 01100 dwell 2-7 ahead
    [0, 0], // reach 01100 dwell 8+ ahead
    [0, 0], // reach 11100 dwell 1 behind
    [0, 0], // reach 11100 dwell 2-7 behind
    [0, 0], // reach 11100 dwell 8+ behind
    [0, 0], // reach 11100 dwell 1 ahead
    [0, 0], // reach 11100 dwell 2-7 ahead
    [0, 0], // reach 11100 dwell 8+ ahead
    [25128208, 31236795], // reach 00010 dwell 1 behind
    [25919349, 31310232], // reach 00010 dwell 2-7 behind
    [24643223, 30978905], // reach 00010 dwell 8+ behind
    [30831721, 22684670], // reach 00010 dwell 1 ahead
    [31386833, 25158155], // reach 00010 dwell 2-7 ahead
    [26533979, 31848250], // reach 00010 dwell 8+ ahead
    [0, 0], // reach 10010 dwell 1 behind
    [0, 0], // reach 10010 dwell 2-7 behind
    [0, 0], // reach 10010 dwell 8+ behind
    [0, 0], // reach 10010 dwell 1 ahead
    [0, 0], // reach 10010 dwell 2-7 ahead
    [0, 0], // reach 10010 dwell 8+ ahead
    [0, 0], // reach 01010 dwell 1 behind
    [0, 0], // reach 01010 dwell 2-7 behind
    [0, 0], // reach 01010 dwell 8+ behind
    [0, 0], // reach 01010 dwell 1 ahead
    [0, 0], // reach 01010 dwell 2-7 ahead
    [0, 0], // reach 01010 dwell 8+ ahead
    [0, 0], // reach 11010 dwell 1 behind
    [0, 0], // reach 11010 dwell 2-7 behind
    [0, 0], // reach 11010 dwell 8+ behind
    [0, 0], // reach 11010 dwell 1 ahead
    [0, 0], // reach 11010 dwell 2-7 ahead
    [0, 0], // reach 11010 dwell 8+ ahead
    [0, 0], // reach 00110 dwell 1 behind
    [0, 0], // reach 00110 dwell 2-7 behind
    [0, 0], // reach 00110 dwell 8+ behind
    [0, 0], // reach 00110 dwell 1 ahead
    [0, 0], // reach 00110 dwell 2-7 ahead
    [0, 0], // reach 00110 dwell 8+ ahead
    [0, 0], // reach 10110 dwell 1 behind
    [0, 0], // reach 10110 dwell 2-7 behind
    [0, 0], // reach 10110 dwell 8+ behind
    [0, 0], // reach 10110 dwell 1 ahead
    [0, 0], // reach 10110 dwell 2-7 ahead
    [0, 0], // reach 10110 dwell 8+ ahead
    [0, 0], // reach 01110 dwell 1 behind
    [0, 0], // reach 01110 dwell 2-7 behind
    [0, 0], // reach 01110 dwell 8+ behind
    [0, 0], // reach 01110 dwell 1 ahead
    [0, 0], // reach 01110 dwell 2-7 ahead
    [0, 0], // reach 01110 dwell 8+ ahead
    [0, 0], // reach 11110 dwell 1 behind
    [0, 0], // reach 11110 dwell 2-7 behind
    [0, 0], // reach 11110 dwell 8+ behind
    [0, 0], // reach 11110 dwell 1 ahead
    [0, 0], // reach 11110 dwell 2-7 ahead
    [0, 0], // reach 11110 dwell 8+ ahead
    [31250855, 25337470], // reach 00001 dwell 1 behind
    [25916225, 31336179], // reach 00001 dwell 2-7 behind
    [31022789, 23180873], // reach 00001 dwell 8+ behind
    [30834161, 21892126], // reach 00001 dwell 1 ahead
    [31387608, 24358896], // reach 00001 dwell 2-7 ahead
    [26329371, 31850139], // reach 00001 dwell 8+ ahead
    [0, 0], // reach 10001 dwell 1 behind
    [0, 0], // reach 10001 dwell 2-7 behind
    [0, 0], // reach 10001 dwell 8+ behind
    [0, 0], // reach 10001 dwell 1 ahead
    [0, 0], // reach 10001 dwell 2-7 ahead
    [0, 0], // reach 10001 dwell 8+ ahead
    [0, 0], // reach 01001 dwell 1 behind
    [0, 0], // reach 01001 dwell 2-7 behind
    [0, 0], // reach 01001 dwell 8+ behind
    [0, 0], // reach 01001 dwell 1 ahead
    [0, 0], // reach 01001 dwell 2-7 ahead
    [0, 0], // reach 01001 dwell 8+ ahead
    [0, 0], // reach 11001 dwell 1 behind
    [0, 0], // reach 11001 dwell 2-7 behind
    [0, 0], // reach 11001 dwell 8+ behind
    [0, 0], // reach 11001 dwell 1 ahead
    [0, 0], // reach 11001 dwell 2-7 ahead
    [0, 0], // reach 11001 dwell 8+ ahead
    [0, 0], // reach 00101 dwell 1 behind
    [0, 0], // reach 00101 dwell 2-7 behind
    [0, 0], // reach 00101 dwell 8+ behind
    [0, 0], // reach 00101 dwell 1 ahead
    [0, 0], // reach 00101 dwell 2-7 ahead
    [0, 0], // reach 00101 dwell 8+ ahead
    [0, 0], // reach 10101 dwell 1 behind
    [0, 0], // reach 10101 dwell 2-7 behind
    [0, 0], // reach 10101 dwell 8+ behind
    [0, 0], // reach 10101 dwell 1 ahead
    [0, 0], // reach 10101 dwell 2-7 ahead
    [0, 0], // reach 10101 dwell 8+ ahead
    [0, 0], // reach 01101 dwell 1 behind
    [0, 0], // reach 01101 dwell 2-7 behind
    [0, 0], // reach 01101 dwell 8+ behind
    [0, 0], // reach 01101 dwell 1 ahead
    [0, 0], // reach 01101 dwell 2-7 ahead
    [0, 0], // reach 01101 dwell 8+ ahead
    [0, 0], // reach 11101 dwell 1 behind
    [0, 0], // reach 11101 dwell 2-7 behind
    [0, 0], // reach 11101 dwell 8+ behind
    [0, 0], // reach 11101 dwell 1 ahead
    [0, 0], // reach 11101 dwell 2-7 ahead
    [0, 0], // reach 11101 dwell 8+ ahead
    [0, 0], // reach 00011 dwell 1 behind
    [0, 0], // reach 00011 dwell 2-7 behind
    [0, 0], // reach 00011 dwell 8+ behind
    [0, 0], // reach 00011 dwell 1 ahead
    [0, 0], // reach 00011 dwell 2-7 ahead
    [0, 0], // reach 00011 dwell 8+ ahead
    [0, 0], // reach 10011 dwell 1 behind
    [0, 0], // reach 10011 dwell 2-7 behind
    [0, 0], // reach 10011 dwell 8+ behind
    [0, 0], // reach 10011 dwell 1 ahead
    [0, 0], // reach 10011 dwell 2-7 ahead
    [0, 0], // reach 10011 dwell 8+ ahead
    [0, 0], // reach 01011 dwell 1 behind
    [0, 0], // reach 01011 dwell 2-7 behind
    [0, 0], // reach 01011 dwell 8+ behind
    [0, 0], // reach 01011 dwell 1 ahead
    [0, 0], // reach 01011 dwell 2-7 ahead
    [0, 0], // reach 01011 dwell 8+ ahead
    [0, 0], // reach 11011 dwell 1 behind
    [0, 0], // reach 11011 dwell 2-7 behind
    [0, 0], // reach 11011 dwell 8+ behind
    [0, 0], // reach 11011 dwell 1 ahead
    [0, 0], // reach 11011 dwell 2-7 ahead
    [0, 0], // reach 11011 dwell 8+ ahead
    [0, 0], // reach 00111 dwell 1 behind
    [0, 0], // reach 00111 dwell 2-7 behind
    [0, 0], // reach 00111 dwell 8+ behind
    [0, 0], // reach 00111 dwell 1 ahead
    [0, 0], // reach 00111 dwell 2-7 ahead
    [0, 0], // reach 00111 dwell 8+ ahead
    [0, 0], // reach 10111 dwell 1 behind
    [0, 0], // reach 10111 dwell 2-7 behind
    [0, 0], // reach 10111 dwell 8+ behind
    [0, 0], // reach 10111 dwell 1 ahead
    [0, 0], // reach 10111 dwell 2-7 ahead
    [0, 0], // reach 10111 dwell 8+ ahead
    [0, 0], // reach 01111 dwell 1 behind
    [0, 0], // reach 01111 dwell 2-7 behind
    [0, 0], // reach 01111 dwell 8+ behind
    [0, 0], // reach 01111 dwell 1 ahead
    [0, 0], // reach 01111 dwell 2-7 ahead
    [0, 0], // reach 01111 dwell 8+ ahead
    [0, 0], // reach 11111 dwell 1 behind
    [0, 0], // reach 11111 dwell 2-7 behind
    [0, 0], // reach 11111 dwell 8+ behind
    [0, 0], // reach 11111 dwell 1 ahead
    [0, 0], // reach 11111 dwell 2-7 ahead
    [0, 0], // reach 11111 dwell 8+ ahead
    [0, 0], // none
];
/// The table, greedy cache computed at compile time.
pub const TABLE: controller::QTable<controller::I8F24, STATES, 2> = controller::QTable::from_bits(&Q_BITS);
/// The state space the table was trained on.
pub const fn space() -> Option<controller::StateSpace> {
    controller::StateSpace::shared_side(RINGS, &DWELL_EDGES)
}
/// The node space: every ring of any tube of at least 5 rings runs the table.
pub const fn nodes() -> Option<controller::NodeSpace> {
    match space() {
        Some(space) => controller::NodeSpace::new(space),
        None => None,
    }
}
