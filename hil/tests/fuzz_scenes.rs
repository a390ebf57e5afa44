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

/// Issue 25 item 8: seven scenes of the long fuzz (seed 1) that `"substep"` ran at a step the
/// check found safe, stopped by BolusTooFast within a few steps, and that ran to the end with
/// twice the substeps. Each has a heavily damped bolus several tube radii long (diameter 17 to
/// 47 in a tube of radius 1), whose contacts lie mostly off its ring plane: the bolus is stiffest
/// along the axis, which the check now counts (`plant::stability`). Under `"substep"` each now
/// runs to the end.
#[test]
fn a_long_damped_bolus_gets_the_substeps_its_axial_contacts_need() {
    let scenes = [
        "radius=1e0 thickness=4e-1 length=7.118236315102544e1 bolus_diameter=4.684621466489125e1 \
         bolus_z0=6.900823160515863e1 k_s=1.1494443082096966e1 k_n=3.2457434507976636e1 \
         gamma_n=9.076361472713782e1 f_c=9.14624438023942e-1 sensor_threshold=1.4935822946863278e-2 steps=121",
        "radius=1e0 thickness=4e-1 length=2.797397894940762e1 bolus_diameter=2.124812190014327e1 \
         bolus_z0=2.7220283532735348e1 particle_mass=2.0815739224326837e1 gamma_n=3.615383938301928e1 \
         dt=1.3886442770607757e-2 rings=25 particles_per_ring=47 substeps=6 steps=23",
        "radius=1e0 thickness=1.4240686396771673e-1 length=6.663591117367828e1 \
         bolus_diameter=2.6670394326096435e1 bolus_z0=4.254458876731375e1 particle_mass=1.163049090439336e1 \
         gamma_n=2.683913708541959e1 f_c=1.2576330351122476e2 dt=4.6136547777245185e-2 rings=17 \
         particles_per_ring=29 substeps=8 steps=30 integrator=\"tether_exact\"",
        "radius=1e0 thickness=4e-1 length=6.1292037600803916e1 bolus_diameter=3.782183304688455e1 \
         bolus_z0=1.7088383462232088e1 k_s=6.276561007311911e1 bolus_mass=1.1530504367088863e1 \
         k_n=3.4707487364671266e1 gamma_n=2.4977759976099847e1 sensor_threshold=7.491607930745457e-3 \
         particles_per_ring=47 steps=48 sensing=\"threshold\"",
        "radius=1e0 thickness=4e-1 length=2.025552014603971e1 bolus_diameter=1.7601072832873925e1 \
         bolus_z0=1.4552435537863563e1 particle_mass=2.3069964861608376e0 gamma_n=8.620249216860365e1 \
         dt=1.2853970650978687e-2 rings=18 substeps=4 steps=153",
        "radius=1e0 thickness=1.8804629222844697e-2 length=7.449411178618531e1 bolus_diameter=3.85075509083778e1 \
         bolus_z0=4.9364103523492524e1 particle_mass=2.5252182618200045e1 bolus_mass=1.15437092181532e2 \
         k_n=6.043626769321477e1 gamma_n=4.602274064075135e1 sensor_threshold=8.872518802836303e-2 rings=30 \
         particles_per_ring=24 steps=142 integrator=\"tether_exact\"",
        "radius=1e0 thickness=2.8021827310912195e-1 length=4.512427303604431e1 \
         bolus_diameter=2.9662985987440525e1 bolus_z0=1.4836250498926862e0 particle_mass=1.2067331471377456e1 \
         gamma_n=3.612753878943202e1 f_c=1.032270379545914e0 dt=1.025845554022282e-2 \
         sensor_threshold=1.656678783824654e-2 rings=18 steps=59",
    ];
    for scene in scenes {
        let overrides: Vec<String> = scene.split_whitespace().map(String::from).collect();
        let outcome = hil::fuzz::run_scene(&overrides, "substep", 1e9);
        assert!(
            matches!(outcome, hil::fuzz::Outcome::Completed { raised: true, safe: true }),
            "{outcome}: {scene}"
        );
    }
}
