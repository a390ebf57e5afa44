//! A small version of the scene fuzz (the long one is
//! `cargo run --release -p hil --example fuzz_scenes`): no run ends without
//! an error with a non-physical result, in any `unsafe_step` mode.

#[test]
fn no_random_scene_ends_well_with_a_non_physical_result() {
    let tally = hil::fuzz::fuzz(200, 7, 2e7, |_| {});
    eprintln!("{}", tally.markdown());
    assert!(tally.violations.is_empty(), "{:#?}", tally.violations);
    for &mode in hil::fuzz::MODES {
        let runs: u64 = tally.counts[mode].values().sum();
        assert_eq!(runs, 200, "{mode}");
        // The fuzz must exercise the plant, not only its validation.
        assert!(tally.ran(mode) >= 20, "{mode}: only {} scenes ran\n{}", tally.ran(mode), tally.markdown());
    }
}

/// The fuzz's first find (seed 1): under `allow` the membrane's energy grew
/// to 3.4 times the bound within 3 steps, and the run ended with exit 0,
/// since the energy was checked only every 128 steps. It is now checked at
/// the last step too, and every step when an unsafe step is allowed.
#[test]
fn a_short_unsafe_run_whose_energy_outgrows_the_bound_is_stopped() {
    let overrides: Vec<String> = [
        "length=1.1705190879707505e1",
        "bolus_diameter=8.582280577060827e0",
        "bolus_z0=8.95911862415071e0",
        "particle_mass=3.949015100652163e-2",
        "gamma_n=5.127447038654602e1",
        "f_c=1.5565366232226483e0",
        "dt=4.478258247424737e-2",
        "steps=3",
    ]
    .map(String::from)
    .to_vec();
    assert_eq!(
        hil::fuzz::run_scene(&overrides, "allow", 1e9),
        hil::fuzz::Outcome::Stopped("EnergyGrowth".into())
    );
}
