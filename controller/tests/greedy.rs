//! Greedy control from a const table: runs with and without the `learning`
//! feature (`cargo test -p controller --no-default-features`).

use controller::{ActuatorWord, Controller, QTable, SensorWord, State, StateSpace, Window, I4F12, I8F24};

/// What an exported `q_table.rs` holds: raw I8F24 bits, one row per state.
/// Row k prefers the human window [1 1 0 0 0] (index 3), except ring 10,
/// which prefers [1 1 1 0 0] (index 7); "none" (row 20) is all zero.
const Q_BITS: [[i32; 32]; 21] = {
    let mut bits = [[0i32; 32]; 21];
    let mut k = 0;
    while k < 20 {
        bits[k][3] = 1 << 20;
        bits[k][7] = 1 << 19;
        k += 1;
    }
    bits[10][7] = 1 << 21;
    bits
};

const TABLE: QTable<I8F24, 21> = QTable::from_bits(&Q_BITS);

fn ring(k: u32) -> SensorWord {
    SensorWord::firing(k).unwrap()
}

#[test]
fn const_table_acts_greedily() {
    let space = StateSpace::paper(20).unwrap();
    let mut ctl = Controller::new(space, TABLE).unwrap();
    let step = ctl.greedy_step(ring(5));
    assert_eq!((step.state, step.window, step.explored), (5, Window::HUMAN, false));
    assert_eq!(step.actuator, ActuatorWord::from_bits((1 << 3) | (1 << 4)));
    let step = ctl.greedy_step(ring(10));
    assert_eq!(step.window, Window::parse("11100").unwrap());
    assert_eq!(step.actuator.low_bits(), (1 << 8) | (1 << 9) | (1 << 10));
    let step = ctl.greedy_step(ring(0));
    assert_eq!(step.actuator.low_bits(), (1 << 18) | (1 << 19), "window wraps round the tube");
    let step = ctl.greedy_step(SensorWord::NONE);
    assert_eq!(step.state, 20);
    assert!(step.actuator.is_relaxed());
}

#[test]
fn export_accessors_round_trip() {
    let space = StateSpace::paper(20).unwrap();
    assert_eq!(space.count(), Q_BITS.len());
    for (s, row) in Q_BITS.iter().enumerate() {
        for (a, &bits) in row.iter().enumerate() {
            let w = Window::from_index(a).unwrap();
            assert_eq!(TABLE.bits(s, w), Some(bits));
            assert_eq!(TABLE.value_f64(s, w), Some(f64::from(bits) / f64::from(1 << 24)));
        }
    }
    assert_eq!(space.decode(10).unwrap().to_string(), "ring 10");
    assert_eq!(space.index(State::None), Some(20));
    assert_eq!(TABLE.bits(21, Window::HUMAN), None);
}

#[test]
fn sixteen_bit_table_and_dwell_space() {
    // 2 rings x 2 dwell buckets + none = 5 rows; bucket 1 (dwell >= 3) prefers 11100.
    const BITS: [[i16; 32]; 5] = {
        let mut bits = [[0i16; 32]; 5];
        bits[0][3] = 100;
        bits[1][7] = 100;
        bits[2][3] = 100;
        bits[3][7] = 100;
        bits
    };
    let table = QTable::<I4F12, 5>::from_bits_i16(&BITS);
    let space = StateSpace::dwell(2, &[3]).unwrap();
    let mut ctl = Controller::new(space, table).unwrap();
    let windows: Vec<Window> = (0..4).map(|_| ctl.greedy_step(ring(1)).window).collect();
    let (h, c) = (Window::HUMAN, Window::parse("11100").unwrap());
    assert_eq!(windows, [h, h, c, c]);
    ctl.reset();
    assert_eq!(ctl.greedy_step(ring(1)).window, h, "reset forgets the dwell");
    assert_eq!(ctl.space().decode(3).unwrap().to_string(), "ring 1 dwell 1");
}

#[test]
fn table_must_hold_the_state_space() {
    let space = StateSpace::paper(21).unwrap();
    assert!(Controller::new(space, TABLE).is_none());
}
