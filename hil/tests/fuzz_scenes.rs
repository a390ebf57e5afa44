//! A small version of the scene fuzz (the long one is
//! `cargo run --release -p hil --example fuzz_scenes`): no run ends without
//! an error with a non-physical result, in any `unsafe_step` mode.

#[test]
fn no_random_scene_ends_well_with_a_non_physical_result() {
    let tally = hil::fuzz::fuzz(200, 7, 2e7, |_| {});
    eprintln!("{}", tally.markdown());
    assert!(tally.violations.is_empty(), "{:#?}", tally.violations);
    for mode in hil::fuzz::MODES {
        let runs: u64 = tally.counts[mode].values().sum();
        assert_eq!(runs, 200, "{mode}");
        // The fuzz must exercise the plant, not only its validation.
        assert!(tally.ran(mode) >= 20, "{mode}: only {} scenes ran\n{}", tally.ran(mode), tally.markdown());
    }
}
