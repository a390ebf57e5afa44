//! Wide bus words through the codec: every word of every tube of 1..=1024 rings round-trips.

use super::*;
use crate::bus::{words_for, ActuatorWord, SensorWord, Side, MAX_RINGS};
use crate::value::DefaultFixed;
use crate::window::Window;
extern crate std;
use proptest::prelude::*;
use std::vec::Vec;

fn bytes(f: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = f.encode(&mut buf);
    buf[..n].to_vec()
}

/// A tube of 1..=1024 rings and up to 40 of its rings (with sides).
fn tube_and_rings() -> impl Strategy<Value = (u32, Vec<(u32, bool)>)> {
    (1..=MAX_RINGS)
        .prop_flat_map(|rings| (Just(rings), proptest::collection::vec((0..rings, any::<bool>()), 0..40)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn wide_words_round_trip_through_the_codec((rings, fired) in tube_and_rings(), seq in any::<u8>(),
                                               reward in any::<i32>(), window in 0usize..32) {
        let mut sensor = SensorWord::NONE;
        let mut actuator = ActuatorWord::RELAXED;
        for &(ring, ahead) in &fired {
            sensor = sensor.and(ring, if ahead { Side::Ahead } else { Side::Behind }).unwrap();
            actuator = actuator.with(ring);
        }
        prop_assert!(sensor.fits(rings));
        prop_assert!(sensor.used_words() <= words_for(rings));
        let window = Window::from_index(window).unwrap();
        let msgs = [
            Message::Sense { sensor },
            Message::Learn { sensor, reward: DefaultFixed::from_bits(reward) },
            Message::End { sensor, reward: DefaultFixed::from_bits(reward) },
            Message::Act { actuator, state: 3, window, explored: true },
            Message::Act { actuator: window.actuate(sensor, rings), state: 1, window, explored: false },
        ];
        for msg in msgs {
            let f = Frame::new(seq, msg);
            let b = bytes(&f);
            prop_assert!(b.len() <= MAX_FRAME);
            prop_assert!(!b[1..b.len() - 1].contains(&DELIMITER));
            prop_assert_eq!(Frame::decode(&b), Ok(f));
            // The stream decoder reads it too, never past its end.
            let mut d = Decoder::new();
            let mut at = 0;
            let mut got = None;
            while at < b.len() {
                let want = d.wanted();
                let (used, out) = d.push(&b[at..(at + want).min(b.len())]);
                at += used;
                if let Some(out) = out {
                    got = Some(out);
                    prop_assert_eq!(at, b.len(), "decoded before the frame's end");
                }
            }
            prop_assert_eq!(got, Some(Ok(f)));
        }
    }
}

/// A word count past the word's own (a zero top word), past the bus, or bytes after the
/// fields: intact frames from a wrong sender, each refused.
#[test]
fn non_canonical_wide_words_are_refused() {
    let raw_of = |payload: &[u8], kind: u8| {
        let mut raw = std::vec![kind, 1];
        raw.extend((payload.len() as u16).to_le_bytes());
        raw.extend(payload);
        let crc = crc16(&raw);
        raw.extend(crc.to_le_bytes());
        raw
    };
    let sense = Kind::Sense.byte();
    // Ring 0 fires, sent as two words: a zero top word.
    let mut two = std::vec![2u8, 1, 0, 0, 0, 0, 0, 0, 0];
    two.extend([0u8; 8]);
    assert_eq!(Frame::decode_raw(&raw_of(&two, sense)), Err(FrameError::Payload));
    let mut past = std::vec![33u8];
    past.extend(std::vec![0xFFu8; 33 * 8]);
    assert!(Frame::decode_raw(&raw_of(&past, sense)).is_err());
    // The one-word encoding with a byte after it.
    let one = [1u8, 1, 0, 0, 0, 0, 0, 0, 0, 7];
    assert_eq!(Frame::decode_raw(&raw_of(&one, sense)), Err(FrameError::Length(10)));
    assert_eq!(
        Frame::decode_raw(&raw_of(&one[..9], sense)).map(|f| f.msg),
        Ok(Message::Sense { sensor: SensorWord::firing(0).unwrap() })
    );
}
