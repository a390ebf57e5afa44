use super::*;
extern crate std;

#[test]
fn sensor_word_holds_rings_with_their_sides() {
    assert_eq!(SensorWord::NONE.ring(), None);
    assert_eq!(SensorWord::firing(7).map(|w| w.ring()), Some(Some(7)));
    assert_eq!(SensorWord::firing(MAX_RINGS), None);
    assert_eq!(SensorWord::firing(MAX_RINGS - 1).and_then(|w| w.ring()), Some(MAX_RINGS - 1));
    assert_eq!(SensorWord::firing(7).and_then(|w| w.side()), Some(Side::Behind));
    assert_eq!(SensorWord::NONE.side(), None);
    // Neighbours fire together, each with its own side.
    let w = SensorWord::firing_side(4, Side::Ahead, 20).and_then(|w| w.and(5, Side::Behind)).unwrap();
    assert_eq!((w.side_of(4), w.side_of(5), w.side_of(6)), (Some(Side::Ahead), Some(Side::Behind), None));
    assert_eq!((w.count(), w.ring_on(20), w.fits(20), w.fits(5)), (2, None, true, false));
    assert_eq!(SensorWord::from_planes(&[0b10], &[0b01]), None, "an ahead bit without its fire bit");
    assert_eq!(SensorWord::from_planes(&[0b10, 0], &[0b10, 0]), SensorWord::firing_side(1, Side::Ahead, 3));
    assert_eq!(SensorWord::from_planes(&[0; BUS_WORDS + 1], &[0; BUS_WORDS + 1]), None);
}

/// Every (ring, side) of tubes of 3..=MAX_RINGS rings (a sample past 40)
/// decodes to its ring and side, and fits exactly the tubes it is on.
#[test]
fn side_words_decode_to_their_ring_and_side() {
    for rings in (3..=40).chain([63, 64, 65, 100, 1000, MAX_RINGS]) {
        for ring in (0..rings).filter(|r| rings <= 40 || r % 7 == 0 || *r + 1 == rings) {
            for side in [Side::Behind, Side::Ahead] {
                let word = SensorWord::firing_side(ring, side, rings).unwrap();
                let read = SensorWord::from_planes(word.fire_words(), word.ahead_words()).unwrap();
                assert_eq!(read, word);
                assert_eq!(read.one_on(rings), Some((ring, side == Side::Ahead)), "{rings} {ring}");
                assert!(read.fits(rings) && read.fits(ring + 1) && !read.fits(ring), "{rings} {ring}");
                assert_eq!(read.used_words(), words_for(ring + 1));
            }
        }
    }
    assert_eq!(SensorWord::firing_side(0, Side::Ahead, 2), None);
    assert_eq!(SensorWord::firing_side(20, Side::Behind, 20), None);
    assert_eq!(SensorWord::firing_side(3, Side::Behind, MAX_RINGS + 1), None);
    assert!(SensorWord::NONE.fits(0));
}

/// `ring_on` is the one firing ring where the word fits, else `None`, for
/// words of one and two neurons on tubes of 0..=70 rings.
#[test]
fn ring_on_is_ring_where_the_word_fits() {
    let mut words = std::vec![SensorWord::NONE];
    for a in 0..70 {
        words.push(SensorWord::firing(a).unwrap());
        for b in (a + 1..70).step_by(3) {
            words.push(SensorWord::firing(a).unwrap().and(b, Side::Ahead).unwrap());
        }
    }
    for rings in 0..=70 {
        for word in &words {
            let want = if word.fits(rings) && word.count() == 1 { word.ring() } else { None };
            assert_eq!(word.ring_on(rings), want, "{word:?} on {rings} rings");
            let all_on = word.rings().all(|r| r < rings);
            assert_eq!(word.fits(rings), all_on, "{word:?} on {rings} rings");
        }
    }
}

#[test]
fn actuator_word_sets_and_reads_rings() {
    let w = ActuatorWord::RELAXED.with(3).with(19).with(40).with(MAX_RINGS);
    assert!(w.contracts(3) && w.contracts(19) && w.contracts(40));
    assert!(!w.contracts(4) && !w.contracts(41) && !w.contracts(MAX_RINGS));
    assert_eq!(w.words(), &[(1 << 3) | (1 << 19), 1 << 8]);
    assert_eq!(w.word64(0), (1 << 3) | (1 << 19) | (1 << 40));
    assert_eq!(w.rings().collect::<std::vec::Vec<_>>(), [3, 19, 40]);
    let low = ActuatorWord::from_bits(1 << 3);
    assert_eq!(w.minus(&low).union(&low), w);
    assert_eq!(w.minus(&w), ActuatorWord::RELAXED);
    assert_eq!(ActuatorWord::from_words(w.words()), Some(w));
    assert_eq!(
        (tube_mask(0, 20), tube_mask(1, 20), tube_mask(1, 64), tube_mask(1, 40)),
        (0xF_FFFF, 0, !0, 0xFF)
    );
}

/// `PERISTALSIS_BUS_RINGS`: unset is the default 1024; a multiple of 32 up to 255 words is a width.
#[test]
fn the_bus_width_comes_from_the_build() {
    assert_eq!(bus_rings(None), DEFAULT_BUS_RINGS);
    for (text, rings) in [("32", 32), ("128", 128), ("0128", 128), ("1024", 1024), ("8160", WIRE_RINGS)] {
        assert_eq!(bus_rings(Some(text)), rings, "{text}");
    }
    assert_eq!(BUS_WORDS as u32 * 32, MAX_RINGS);
    const { assert!(SPACE_RINGS >= MAX_RINGS && SPACE_RINGS >= DEFAULT_BUS_RINGS) };
}

/// Anything else fails (at compile time, where `MAX_RINGS` is evaluated).
#[test]
fn a_bus_width_that_is_not_whole_words_within_the_protocol_is_refused() {
    for text in ["", "0", "100", "8192", "99999999999", "12a", "-32", " 32"] {
        let refused = std::panic::catch_unwind(|| bus_rings(Some(text))).is_err();
        assert!(refused, "PERISTALSIS_BUS_RINGS={text:?} must be refused");
    }
}
