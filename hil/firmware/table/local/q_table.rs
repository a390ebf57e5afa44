// Q-table exported by `peristalsis train`: configuration `local`, seed 1.
// State side:32 on 20 rings; values are I8F24 bits (value = bits / 2^24).
// Include it in a crate that depends on `controller`:
//     include!("q_table.rs");
//     let nodes = controller::NodePolicy::<STATES, 128>::from_table(nodes().unwrap(), &TABLE);

/// Rings on the tube.
pub const RINGS: u32 = 20;
/// Dwell bucket edges of the state space (steps).
pub const DWELL_EDGES: [u16; 1] = [32];
/// Table rows: one per state.
pub const STATES: usize = 125;
/// Row names, in row order.
pub const STATE_NAMES: [&str; STATES] = [
    "reach 10000 dwell 0 behind",
    "reach 10000 dwell 1 behind",
    "reach 10000 dwell 0 ahead",
    "reach 10000 dwell 1 ahead",
    "reach 01000 dwell 0 behind",
    "reach 01000 dwell 1 behind",
    "reach 01000 dwell 0 ahead",
    "reach 01000 dwell 1 ahead",
    "reach 11000 dwell 0 behind",
    "reach 11000 dwell 1 behind",
    "reach 11000 dwell 0 ahead",
    "reach 11000 dwell 1 ahead",
    "reach 00100 dwell 0 behind",
    "reach 00100 dwell 1 behind",
    "reach 00100 dwell 0 ahead",
    "reach 00100 dwell 1 ahead",
    "reach 10100 dwell 0 behind",
    "reach 10100 dwell 1 behind",
    "reach 10100 dwell 0 ahead",
    "reach 10100 dwell 1 ahead",
    "reach 01100 dwell 0 behind",
    "reach 01100 dwell 1 behind",
    "reach 01100 dwell 0 ahead",
    "reach 01100 dwell 1 ahead",
    "reach 11100 dwell 0 behind",
    "reach 11100 dwell 1 behind",
    "reach 11100 dwell 0 ahead",
    "reach 11100 dwell 1 ahead",
    "reach 00010 dwell 0 behind",
    "reach 00010 dwell 1 behind",
    "reach 00010 dwell 0 ahead",
    "reach 00010 dwell 1 ahead",
    "reach 10010 dwell 0 behind",
    "reach 10010 dwell 1 behind",
    "reach 10010 dwell 0 ahead",
    "reach 10010 dwell 1 ahead",
    "reach 01010 dwell 0 behind",
    "reach 01010 dwell 1 behind",
    "reach 01010 dwell 0 ahead",
    "reach 01010 dwell 1 ahead",
    "reach 11010 dwell 0 behind",
    "reach 11010 dwell 1 behind",
    "reach 11010 dwell 0 ahead",
    "reach 11010 dwell 1 ahead",
    "reach 00110 dwell 0 behind",
    "reach 00110 dwell 1 behind",
    "reach 00110 dwell 0 ahead",
    "reach 00110 dwell 1 ahead",
    "reach 10110 dwell 0 behind",
    "reach 10110 dwell 1 behind",
    "reach 10110 dwell 0 ahead",
    "reach 10110 dwell 1 ahead",
    "reach 01110 dwell 0 behind",
    "reach 01110 dwell 1 behind",
    "reach 01110 dwell 0 ahead",
    "reach 01110 dwell 1 ahead",
    "reach 11110 dwell 0 behind",
    "reach 11110 dwell 1 behind",
    "reach 11110 dwell 0 ahead",
    "reach 11110 dwell 1 ahead",
    "reach 00001 dwell 0 behind",
    "reach 00001 dwell 1 behind",
    "reach 00001 dwell 0 ahead",
    "reach 00001 dwell 1 ahead",
    "reach 10001 dwell 0 behind",
    "reach 10001 dwell 1 behind",
    "reach 10001 dwell 0 ahead",
    "reach 10001 dwell 1 ahead",
    "reach 01001 dwell 0 behind",
    "reach 01001 dwell 1 behind",
    "reach 01001 dwell 0 ahead",
    "reach 01001 dwell 1 ahead",
    "reach 11001 dwell 0 behind",
    "reach 11001 dwell 1 behind",
    "reach 11001 dwell 0 ahead",
    "reach 11001 dwell 1 ahead",
    "reach 00101 dwell 0 behind",
    "reach 00101 dwell 1 behind",
    "reach 00101 dwell 0 ahead",
    "reach 00101 dwell 1 ahead",
    "reach 10101 dwell 0 behind",
    "reach 10101 dwell 1 behind",
    "reach 10101 dwell 0 ahead",
    "reach 10101 dwell 1 ahead",
    "reach 01101 dwell 0 behind",
    "reach 01101 dwell 1 behind",
    "reach 01101 dwell 0 ahead",
    "reach 01101 dwell 1 ahead",
    "reach 11101 dwell 0 behind",
    "reach 11101 dwell 1 behind",
    "reach 11101 dwell 0 ahead",
    "reach 11101 dwell 1 ahead",
    "reach 00011 dwell 0 behind",
    "reach 00011 dwell 1 behind",
    "reach 00011 dwell 0 ahead",
    "reach 00011 dwell 1 ahead",
    "reach 10011 dwell 0 behind",
    "reach 10011 dwell 1 behind",
    "reach 10011 dwell 0 ahead",
    "reach 10011 dwell 1 ahead",
    "reach 01011 dwell 0 behind",
    "reach 01011 dwell 1 behind",
    "reach 01011 dwell 0 ahead",
    "reach 01011 dwell 1 ahead",
    "reach 11011 dwell 0 behind",
    "reach 11011 dwell 1 behind",
    "reach 11011 dwell 0 ahead",
    "reach 11011 dwell 1 ahead",
    "reach 00111 dwell 0 behind",
    "reach 00111 dwell 1 behind",
    "reach 00111 dwell 0 ahead",
    "reach 00111 dwell 1 ahead",
    "reach 10111 dwell 0 behind",
    "reach 10111 dwell 1 behind",
    "reach 10111 dwell 0 ahead",
    "reach 10111 dwell 1 ahead",
    "reach 01111 dwell 0 behind",
    "reach 01111 dwell 1 behind",
    "reach 01111 dwell 0 ahead",
    "reach 01111 dwell 1 ahead",
    "reach 11111 dwell 0 behind",
    "reach 11111 dwell 1 behind",
    "reach 11111 dwell 0 ahead",
    "reach 11111 dwell 1 ahead",
    "none",
];
/// The rows by the dwell range they cover (consecutive steps the ring has fired, 1 on the first).
pub const STATE_LABELS: [&str; STATES] = [
    "reach 10000 dwell 1-31 behind",
    "reach 10000 dwell 32+ behind",
    "reach 10000 dwell 1-31 ahead",
    "reach 10000 dwell 32+ ahead",
    "reach 01000 dwell 1-31 behind",
    "reach 01000 dwell 32+ behind",
    "reach 01000 dwell 1-31 ahead",
    "reach 01000 dwell 32+ ahead",
    "reach 11000 dwell 1-31 behind",
    "reach 11000 dwell 32+ behind",
    "reach 11000 dwell 1-31 ahead",
    "reach 11000 dwell 32+ ahead",
    "reach 00100 dwell 1-31 behind",
    "reach 00100 dwell 32+ behind",
    "reach 00100 dwell 1-31 ahead",
    "reach 00100 dwell 32+ ahead",
    "reach 10100 dwell 1-31 behind",
    "reach 10100 dwell 32+ behind",
    "reach 10100 dwell 1-31 ahead",
    "reach 10100 dwell 32+ ahead",
    "reach 01100 dwell 1-31 behind",
    "reach 01100 dwell 32+ behind",
    "reach 01100 dwell 1-31 ahead",
    "reach 01100 dwell 32+ ahead",
    "reach 11100 dwell 1-31 behind",
    "reach 11100 dwell 32+ behind",
    "reach 11100 dwell 1-31 ahead",
    "reach 11100 dwell 32+ ahead",
    "reach 00010 dwell 1-31 behind",
    "reach 00010 dwell 32+ behind",
    "reach 00010 dwell 1-31 ahead",
    "reach 00010 dwell 32+ ahead",
    "reach 10010 dwell 1-31 behind",
    "reach 10010 dwell 32+ behind",
    "reach 10010 dwell 1-31 ahead",
    "reach 10010 dwell 32+ ahead",
    "reach 01010 dwell 1-31 behind",
    "reach 01010 dwell 32+ behind",
    "reach 01010 dwell 1-31 ahead",
    "reach 01010 dwell 32+ ahead",
    "reach 11010 dwell 1-31 behind",
    "reach 11010 dwell 32+ behind",
    "reach 11010 dwell 1-31 ahead",
    "reach 11010 dwell 32+ ahead",
    "reach 00110 dwell 1-31 behind",
    "reach 00110 dwell 32+ behind",
    "reach 00110 dwell 1-31 ahead",
    "reach 00110 dwell 32+ ahead",
    "reach 10110 dwell 1-31 behind",
    "reach 10110 dwell 32+ behind",
    "reach 10110 dwell 1-31 ahead",
    "reach 10110 dwell 32+ ahead",
    "reach 01110 dwell 1-31 behind",
    "reach 01110 dwell 32+ behind",
    "reach 01110 dwell 1-31 ahead",
    "reach 01110 dwell 32+ ahead",
    "reach 11110 dwell 1-31 behind",
    "reach 11110 dwell 32+ behind",
    "reach 11110 dwell 1-31 ahead",
    "reach 11110 dwell 32+ ahead",
    "reach 00001 dwell 1-31 behind",
    "reach 00001 dwell 32+ behind",
    "reach 00001 dwell 1-31 ahead",
    "reach 00001 dwell 32+ ahead",
    "reach 10001 dwell 1-31 behind",
    "reach 10001 dwell 32+ behind",
    "reach 10001 dwell 1-31 ahead",
    "reach 10001 dwell 32+ ahead",
    "reach 01001 dwell 1-31 behind",
    "reach 01001 dwell 32+ behind",
    "reach 01001 dwell 1-31 ahead",
    "reach 01001 dwell 32+ ahead",
    "reach 11001 dwell 1-31 behind",
    "reach 11001 dwell 32+ behind",
    "reach 11001 dwell 1-31 ahead",
    "reach 11001 dwell 32+ ahead",
    "reach 00101 dwell 1-31 behind",
    "reach 00101 dwell 32+ behind",
    "reach 00101 dwell 1-31 ahead",
    "reach 00101 dwell 32+ ahead",
    "reach 10101 dwell 1-31 behind",
    "reach 10101 dwell 32+ behind",
    "reach 10101 dwell 1-31 ahead",
    "reach 10101 dwell 32+ ahead",
    "reach 01101 dwell 1-31 behind",
    "reach 01101 dwell 32+ behind",
    "reach 01101 dwell 1-31 ahead",
    "reach 01101 dwell 32+ ahead",
    "reach 11101 dwell 1-31 behind",
    "reach 11101 dwell 32+ behind",
    "reach 11101 dwell 1-31 ahead",
    "reach 11101 dwell 32+ ahead",
    "reach 00011 dwell 1-31 behind",
    "reach 00011 dwell 32+ behind",
    "reach 00011 dwell 1-31 ahead",
    "reach 00011 dwell 32+ ahead",
    "reach 10011 dwell 1-31 behind",
    "reach 10011 dwell 32+ behind",
    "reach 10011 dwell 1-31 ahead",
    "reach 10011 dwell 32+ ahead",
    "reach 01011 dwell 1-31 behind",
    "reach 01011 dwell 32+ behind",
    "reach 01011 dwell 1-31 ahead",
    "reach 01011 dwell 32+ ahead",
    "reach 11011 dwell 1-31 behind",
    "reach 11011 dwell 32+ behind",
    "reach 11011 dwell 1-31 ahead",
    "reach 11011 dwell 32+ ahead",
    "reach 00111 dwell 1-31 behind",
    "reach 00111 dwell 32+ behind",
    "reach 00111 dwell 1-31 ahead",
    "reach 00111 dwell 32+ ahead",
    "reach 10111 dwell 1-31 behind",
    "reach 10111 dwell 32+ behind",
    "reach 10111 dwell 1-31 ahead",
    "reach 10111 dwell 32+ ahead",
    "reach 01111 dwell 1-31 behind",
    "reach 01111 dwell 32+ behind",
    "reach 01111 dwell 1-31 ahead",
    "reach 01111 dwell 32+ ahead",
    "reach 11111 dwell 1-31 behind",
    "reach 11111 dwell 32+ behind",
    "reach 11111 dwell 1-31 ahead",
    "reach 11111 dwell 32+ ahead",
    "none",
];
/// The greedy muscle of each node row (every ring runs this table).
pub const POLICY: [&str; STATES] = [
    "relax", // reach 10000 dwell 1-31 behind
    "contract", // reach 10000 dwell 32+ behind
    "relax", // reach 10000 dwell 1-31 ahead
    "relax", // reach 10000 dwell 32+ ahead
    "relax", // reach 01000 dwell 1-31 behind
    "relax", // reach 01000 dwell 32+ behind
    "contract", // reach 01000 dwell 1-31 ahead
    "relax", // reach 01000 dwell 32+ ahead
    "relax", // reach 11000 dwell 1-31 behind
    "relax", // reach 11000 dwell 32+ behind
    "relax", // reach 11000 dwell 1-31 ahead
    "relax", // reach 11000 dwell 32+ ahead
    "relax", // reach 00100 dwell 1-31 behind
    "contract", // reach 00100 dwell 32+ behind
    "relax", // reach 00100 dwell 1-31 ahead
    "contract", // reach 00100 dwell 32+ ahead
    "relax", // reach 10100 dwell 1-31 behind
    "relax", // reach 10100 dwell 32+ behind
    "relax", // reach 10100 dwell 1-31 ahead
    "relax", // reach 10100 dwell 32+ ahead
    "relax", // reach 01100 dwell 1-31 behind
    "relax", // reach 01100 dwell 32+ behind
    "relax", // reach 01100 dwell 1-31 ahead
    "relax", // reach 01100 dwell 32+ ahead
    "relax", // reach 11100 dwell 1-31 behind
    "relax", // reach 11100 dwell 32+ behind
    "relax", // reach 11100 dwell 1-31 ahead
    "relax", // reach 11100 dwell 32+ ahead
    "contract", // reach 00010 dwell 1-31 behind
    "relax", // reach 00010 dwell 32+ behind
    "contract", // reach 00010 dwell 1-31 ahead
    "contract", // reach 00010 dwell 32+ ahead
    "relax", // reach 10010 dwell 1-31 behind
    "relax", // reach 10010 dwell 32+ behind
    "relax", // reach 10010 dwell 1-31 ahead
    "relax", // reach 10010 dwell 32+ ahead
    "relax", // reach 01010 dwell 1-31 behind
    "relax", // reach 01010 dwell 32+ behind
    "relax", // reach 01010 dwell 1-31 ahead
    "relax", // reach 01010 dwell 32+ ahead
    "relax", // reach 11010 dwell 1-31 behind
    "relax", // reach 11010 dwell 32+ behind
    "relax", // reach 11010 dwell 1-31 ahead
    "relax", // reach 11010 dwell 32+ ahead
    "relax", // reach 00110 dwell 1-31 behind
    "relax", // reach 00110 dwell 32+ behind
    "relax", // reach 00110 dwell 1-31 ahead
    "relax", // reach 00110 dwell 32+ ahead
    "relax", // reach 10110 dwell 1-31 behind
    "relax", // reach 10110 dwell 32+ behind
    "relax", // reach 10110 dwell 1-31 ahead
    "relax", // reach 10110 dwell 32+ ahead
    "relax", // reach 01110 dwell 1-31 behind
    "relax", // reach 01110 dwell 32+ behind
    "relax", // reach 01110 dwell 1-31 ahead
    "relax", // reach 01110 dwell 32+ ahead
    "relax", // reach 11110 dwell 1-31 behind
    "relax", // reach 11110 dwell 32+ behind
    "relax", // reach 11110 dwell 1-31 ahead
    "relax", // reach 11110 dwell 32+ ahead
    "contract", // reach 00001 dwell 1-31 behind
    "relax", // reach 00001 dwell 32+ behind
    "contract", // reach 00001 dwell 1-31 ahead
    "contract", // reach 00001 dwell 32+ ahead
    "relax", // reach 10001 dwell 1-31 behind
    "relax", // reach 10001 dwell 32+ behind
    "relax", // reach 10001 dwell 1-31 ahead
    "relax", // reach 10001 dwell 32+ ahead
    "relax", // reach 01001 dwell 1-31 behind
    "relax", // reach 01001 dwell 32+ behind
    "relax", // reach 01001 dwell 1-31 ahead
    "relax", // reach 01001 dwell 32+ ahead
    "relax", // reach 11001 dwell 1-31 behind
    "relax", // reach 11001 dwell 32+ behind
    "relax", // reach 11001 dwell 1-31 ahead
    "relax", // reach 11001 dwell 32+ ahead
    "relax", // reach 00101 dwell 1-31 behind
    "relax", // reach 00101 dwell 32+ behind
    "relax", // reach 00101 dwell 1-31 ahead
    "relax", // reach 00101 dwell 32+ ahead
    "relax", // reach 10101 dwell 1-31 behind
    "relax", // reach 10101 dwell 32+ behind
    "relax", // reach 10101 dwell 1-31 ahead
    "relax", // reach 10101 dwell 32+ ahead
    "relax", // reach 01101 dwell 1-31 behind
    "relax", // reach 01101 dwell 32+ behind
    "relax", // reach 01101 dwell 1-31 ahead
    "relax", // reach 01101 dwell 32+ ahead
    "relax", // reach 11101 dwell 1-31 behind
    "relax", // reach 11101 dwell 32+ behind
    "relax", // reach 11101 dwell 1-31 ahead
    "relax", // reach 11101 dwell 32+ ahead
    "relax", // reach 00011 dwell 1-31 behind
    "relax", // reach 00011 dwell 32+ behind
    "relax", // reach 00011 dwell 1-31 ahead
    "relax", // reach 00011 dwell 32+ ahead
    "relax", // reach 10011 dwell 1-31 behind
    "relax", // reach 10011 dwell 32+ behind
    "relax", // reach 10011 dwell 1-31 ahead
    "relax", // reach 10011 dwell 32+ ahead
    "relax", // reach 01011 dwell 1-31 behind
    "relax", // reach 01011 dwell 32+ behind
    "relax", // reach 01011 dwell 1-31 ahead
    "relax", // reach 01011 dwell 32+ ahead
    "relax", // reach 11011 dwell 1-31 behind
    "relax", // reach 11011 dwell 32+ behind
    "relax", // reach 11011 dwell 1-31 ahead
    "relax", // reach 11011 dwell 32+ ahead
    "relax", // reach 00111 dwell 1-31 behind
    "relax", // reach 00111 dwell 32+ behind
    "relax", // reach 00111 dwell 1-31 ahead
    "relax", // reach 00111 dwell 32+ ahead
    "relax", // reach 10111 dwell 1-31 behind
    "relax", // reach 10111 dwell 32+ behind
    "relax", // reach 10111 dwell 1-31 ahead
    "relax", // reach 10111 dwell 32+ ahead
    "relax", // reach 01111 dwell 1-31 behind
    "relax", // reach 01111 dwell 32+ behind
    "relax", // reach 01111 dwell 1-31 ahead
    "relax", // reach 01111 dwell 32+ ahead
    "relax", // reach 11111 dwell 1-31 behind
    "relax", // reach 11111 dwell 32+ behind
    "relax", // reach 11111 dwell 1-31 ahead
    "relax", // reach 11111 dwell 32+ ahead
    "relax", // none
];
/// The fixed-point values, raw I8F24 bits, `Q_BITS[state][0 relax, 1 contract]`.
pub const Q_BITS: [[i32; 2]; STATES] = [
    [33273889, 31411838], // reach 10000 dwell 1-31 behind
    [22123263, 26897628], // reach 10000 dwell 32+ behind
    [33644014, 31930077], // reach 10000 dwell 1-31 ahead
    [32044731, 27583273], // reach 10000 dwell 32+ ahead
    [33274169, 31476428], // reach 01000 dwell 1-31 behind
    [26912848, 22571657], // reach 01000 dwell 32+ behind
    [32263456, 33643955], // reach 01000 dwell 1-31 ahead
    [32042685, 27390908], // reach 01000 dwell 32+ ahead
    [0, 0], // reach 11000 dwell 1-31 behind
    [0, 0], // reach 11000 dwell 32+ behind
    [0, 0], // reach 11000 dwell 1-31 ahead
    [0, 0], // reach 11000 dwell 32+ ahead
    [33274193, 31455636], // reach 00100 dwell 1-31 behind
    [22457984, 26971698], // reach 00100 dwell 32+ behind
    [33642991, 32046078], // reach 00100 dwell 1-31 ahead
    [27243352, 32019395], // reach 00100 dwell 32+ ahead
    [0, 0], // reach 10100 dwell 1-31 behind
    [0, 0], // reach 10100 dwell 32+ behind
    [0, 0], // reach 10100 dwell 1-31 ahead
    [0, 0], // reach 10100 dwell 32+ ahead
    [0, 0], // reach 01100 dwell 1-31 behind
    [0, 0], // reach 01100 dwell 32+ behind
    [0, 0], // reach 01100 dwell 1-31 ahead
    [0, 0], // reach 01100 dwell 32+ ahead
    [0, 0], // reach 11100 dwell 1-31 behind
    [0, 0], // reach 11100 dwell 32+ behind
    [0, 0], // reach 11100 dwell 1-31 ahead
    [0, 0], // reach 11100 dwell 32+ ahead
    [31567687, 33274264], // reach 00010 dwell 1-31 behind
    [26939348, 22451618], // reach 00010 dwell 32+ behind
    [32060935, 33643623], // reach 00010 dwell 1-31 ahead
    [27418938, 32043183], // reach 00010 dwell 32+ ahead
    [0, 0], // reach 10010 dwell 1-31 behind
    [0, 0], // reach 10010 dwell 32+ behind
    [0, 0], // reach 10010 dwell 1-31 ahead
    [0, 0], // reach 10010 dwell 32+ ahead
    [0, 0], // reach 01010 dwell 1-31 behind
    [0, 0], // reach 01010 dwell 32+ behind
    [0, 0], // reach 01010 dwell 1-31 ahead
    [0, 0], // reach 01010 dwell 32+ ahead
    [0, 0], // reach 11010 dwell 1-31 behind
    [0, 0], // reach 11010 dwell 32+ behind
    [0, 0], // reach 11010 dwell 1-31 ahead
    [0, 0], // reach 11010 dwell 32+ ahead
    [0, 0], // reach 00110 dwell 1-31 behind
    [0, 0], // reach 00110 dwell 32+ behind
    [0, 0], // reach 00110 dwell 1-31 ahead
    [0, 0], // reach 00110 dwell 32+ ahead
    [0, 0], // reach 10110 dwell 1-31 behind
    [0, 0], // reach 10110 dwell 32+ behind
    [0, 0], // reach 10110 dwell 1-31 ahead
    [0, 0], // reach 10110 dwell 32+ ahead
    [0, 0], // reach 01110 dwell 1-31 behind
    [0, 0], // reach 01110 dwell 32+ behind
    [0, 0], // reach 01110 dwell 1-31 ahead
    [0, 0], // reach 01110 dwell 32+ ahead
    [0, 0], // reach 11110 dwell 1-31 behind
    [0, 0], // reach 11110 dwell 32+ behind
    [0, 0], // reach 11110 dwell 1-31 ahead
    [0, 0], // reach 11110 dwell 32+ ahead
    [31714376, 33273705], // reach 00001 dwell 1-31 behind
    [26902606, 21541696], // reach 00001 dwell 32+ behind
    [32075752, 33643591], // reach 00001 dwell 1-31 ahead
    [27619689, 32042473], // reach 00001 dwell 32+ ahead
    [0, 0], // reach 10001 dwell 1-31 behind
    [0, 0], // reach 10001 dwell 32+ behind
    [0, 0], // reach 10001 dwell 1-31 ahead
    [0, 0], // reach 10001 dwell 32+ ahead
    [0, 0], // reach 01001 dwell 1-31 behind
    [0, 0], // reach 01001 dwell 32+ behind
    [0, 0], // reach 01001 dwell 1-31 ahead
    [0, 0], // reach 01001 dwell 32+ ahead
    [0, 0], // reach 11001 dwell 1-31 behind
    [0, 0], // reach 11001 dwell 32+ behind
    [0, 0], // reach 11001 dwell 1-31 ahead
    [0, 0], // reach 11001 dwell 32+ ahead
    [0, 0], // reach 00101 dwell 1-31 behind
    [0, 0], // reach 00101 dwell 32+ behind
    [0, 0], // reach 00101 dwell 1-31 ahead
    [0, 0], // reach 00101 dwell 32+ ahead
    [0, 0], // reach 10101 dwell 1-31 behind
    [0, 0], // reach 10101 dwell 32+ behind
    [0, 0], // reach 10101 dwell 1-31 ahead
    [0, 0], // reach 10101 dwell 32+ ahead
    [0, 0], // reach 01101 dwell 1-31 behind
    [0, 0], // reach 01101 dwell 32+ behind
    [0, 0], // reach 01101 dwell 1-31 ahead
    [0, 0], // reach 01101 dwell 32+ ahead
    [0, 0], // reach 11101 dwell 1-31 behind
    [0, 0], // reach 11101 dwell 32+ behind
    [0, 0], // reach 11101 dwell 1-31 ahead
    [0, 0], // reach 11101 dwell 32+ ahead
    [0, 0], // reach 00011 dwell 1-31 behind
    [0, 0], // reach 00011 dwell 32+ behind
    [0, 0], // reach 00011 dwell 1-31 ahead
    [0, 0], // reach 00011 dwell 32+ ahead
    [0, 0], // reach 10011 dwell 1-31 behind
    [0, 0], // reach 10011 dwell 32+ behind
    [0, 0], // reach 10011 dwell 1-31 ahead
    [0, 0], // reach 10011 dwell 32+ ahead
    [0, 0], // reach 01011 dwell 1-31 behind
    [0, 0], // reach 01011 dwell 32+ behind
    [0, 0], // reach 01011 dwell 1-31 ahead
    [0, 0], // reach 01011 dwell 32+ ahead
    [0, 0], // reach 11011 dwell 1-31 behind
    [0, 0], // reach 11011 dwell 32+ behind
    [0, 0], // reach 11011 dwell 1-31 ahead
    [0, 0], // reach 11011 dwell 32+ ahead
    [0, 0], // reach 00111 dwell 1-31 behind
    [0, 0], // reach 00111 dwell 32+ behind
    [0, 0], // reach 00111 dwell 1-31 ahead
    [0, 0], // reach 00111 dwell 32+ ahead
    [0, 0], // reach 10111 dwell 1-31 behind
    [0, 0], // reach 10111 dwell 32+ behind
    [0, 0], // reach 10111 dwell 1-31 ahead
    [0, 0], // reach 10111 dwell 32+ ahead
    [0, 0], // reach 01111 dwell 1-31 behind
    [0, 0], // reach 01111 dwell 32+ behind
    [0, 0], // reach 01111 dwell 1-31 ahead
    [0, 0], // reach 01111 dwell 32+ ahead
    [0, 0], // reach 11111 dwell 1-31 behind
    [0, 0], // reach 11111 dwell 32+ behind
    [0, 0], // reach 11111 dwell 1-31 ahead
    [0, 0], // reach 11111 dwell 32+ ahead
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
