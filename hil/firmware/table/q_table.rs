// Q-table exported by `peristalsis train`: configuration `invariant-dwell-hold`, seed 1.
// State shared:2,8 on 20 rings; values are I8F24 bits (value = bits / 2^24).
// Include it in a crate that depends on `controller`:
//     include!("q_table.rs");
//     let ctl = controller::Controller::new(space().unwrap(), TABLE);

/// Rings on the tube.
pub const RINGS: u32 = 20;
/// Dwell bucket edges of the state space (steps).
pub const DWELL_EDGES: [u16; 2] = [2, 8];
/// Table rows: one per state.
pub const STATES: usize = 4;
/// Row names, in row order.
pub const STATE_NAMES: [&str; STATES] = [
    "dwell 0",
    "dwell 1",
    "dwell 2",
    "none",
];
/// The greedy window of each row in the paper's notation (a(i-2)..a(i+2)).
pub const POLICY: [&str; STATES] = [
    "11000",
    "11100",
    "11100",
    "00000",
];
/// The fixed-point values, raw I8F24 bits, `Q_BITS[state][window index]`.
pub const Q_BITS: [[i32; 32]; STATES] = [
    [15060732, 15136880, 15051804, 20908690, 15392008, 15127267, 15423145, 15302623, 15048173, 15151114, 15017319, 15057796, 15201534, 15284149, 15598091, 15443732, 15246107, 14956049, 15627367, 15162619, 15173868, 15220667, 15016840, 14898737, 14943438, 14891675, 14984199, 15329195, 15064536, 15152889, 15351672, 15378842], // dwell 0
    [17693735, 18292257, 17228687, 18783964, 17800278, 18870390, 18908814, 21121677, 17743067, 18220002, 17644276, 18298068, 19240802, 18290790, 19189498, 19171022, 19185937, 19573050, 18746587, 18091375, 18677269, 18714896, 17485196, 18145429, 18454068, 16941733, 18437652, 18468370, 19135943, 19219068, 18474575, 18480120], // dwell 1
    [20503534, 19929499, 19886384, 20340974, 19876503, 20477391, 20545342, 20975330, 19972876, 20353392, 20021105, 20734038, 20477970, 20382310, 20415884, 20582064, 20546247, 20779323, 19887970, 20470792, 20303176, 20309342, 20040249, 20100874, 20369532, 18645168, 20499428, 20557871, 20742349, 20324041, 20531749, 20581450], // dwell 2
    [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], // none
];
/// The table, greedy cache computed at compile time.
pub const TABLE: controller::QTable<controller::I8F24, STATES> = controller::QTable::from_bits(&Q_BITS);
/// The state space the table was trained on.
pub const fn space() -> Option<controller::StateSpace> {
    controller::StateSpace::shared(RINGS, &DWELL_EDGES)
}
