//! Scene families: the `[family]` table of a scene file, its checks, and seeded draws.

use controller::rand_core::SeedableRng;
use plant::{Family, Oesophagus, Scene};
use rand_pcg::Pcg32;
use std::path::Path;

fn shipped() -> Family {
    Family::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/family.toml")).unwrap()
}

fn draws(family: &Family, seed: u64, n: usize) -> Vec<Scene> {
    let mut rng = Pcg32::seed_from_u64(seed);
    (0..n).map(|_| family.draw(&mut rng)).collect()
}

#[test]
fn shipped_family_is_table_1_with_six_ranges() {
    let family = shipped();
    let keys: Vec<&str> = family.ranges().iter().map(|r| r.key).collect();
    assert_eq!(keys, ["k_s", "bolus_diameter", "bolus_mass", "bolus_z0", "k_n", "f_c"]);
    assert_eq!(family.base(), &Scene { unsafe_step: plant::UnsafeStep::Substep, ..Scene::default() });
    assert!(!family.is_fixed());
    let ends = |key: &str| family.ranges().iter().find(|r| r.key == key).map(|r| (r.lo, r.hi)).unwrap();
    assert_eq!(ends("k_s"), (60.0, 150.0));
    assert_eq!(ends("bolus_z0"), (0.0, 8.0));
}

#[test]
fn draws_are_determined_by_the_seed_and_stay_in_range() {
    let family = shipped();
    let a = draws(&family, 7, 500);
    assert_eq!(a, draws(&family, 7, 500), "same seed, same scenes");
    assert_ne!(a, draws(&family, 8, 500), "another seed, other scenes");
    for scene in &a {
        scene.validate().unwrap();
        for r in family.ranges() {
            let v = match r.key {
                "k_s" => scene.k_s,
                "f_c" => scene.f_c,
                "bolus_diameter" => scene.bolus_diameter,
                "bolus_mass" => scene.bolus_mass,
                "k_n" => scene.k_n,
                "bolus_z0" => scene.bolus_z0,
                other => panic!("unexpected key {other}"),
            };
            assert!((r.lo..=r.hi).contains(&v), "{} = {v} outside [{}, {}]", r.key, r.lo, r.hi);
        }
        assert!(scene.bolus_z0 < scene.length);
        assert_eq!((scene.rings, scene.gamma_n, scene.dt), (20, 1.0, 0.025), "keys outside the ranges stay");
    }
    // Uniform: each key's draws spread over its range (mean near the middle, both ends approached).
    let mean = a.iter().map(|s| s.k_s).sum::<f64>() / a.len() as f64;
    assert!((mean - 105.0).abs() < 6.0, "mean k_s {mean}");
    let (lo, hi) = a.iter().fold((f64::MAX, f64::MIN), |(l, h), s| (l.min(s.f_c), h.max(s.f_c)));
    assert!(lo < 16.0 && hi > 39.0, "f_c spans {lo} .. {hi}");
    // Every draw is a plant that starts (the step check passes at every corner).
    for scene in a.iter().take(3) {
        Oesophagus::new(scene).unwrap();
    }
}

#[test]
fn random_start_covers_the_tube_and_fixed_is_one_scene() {
    let base = Scene::default();
    let starts: Vec<f64> =
        draws(&Family::random_start(base.clone()), 1, 400).iter().map(|s| s.bolus_z0).collect();
    assert!(starts.iter().all(|z| (0.0..8.0).contains(z)));
    let spread = starts.iter().fold((8.0f64, 0.0f64), |(l, h), &z| (l.min(z), h.max(z)));
    assert!(spread.0 < 0.1 && spread.1 > 7.9, "starts span {spread:?}");
    let fixed = Family::fixed(base.clone());
    assert!(fixed.is_fixed());
    assert!(draws(&fixed, 3, 4).iter().all(|s| *s == base));
    // A draw at the length itself is the start at 0 (the tube is periodic).
    let edge = Family::new(base, &[("bolus_z0", 8.0, 8.0)]).unwrap();
    assert_eq!(draws(&edge, 1, 1)[0].bolus_z0, 0.0);
}

#[test]
fn family_round_trips_through_toml() {
    let family = shipped();
    let text = family.to_toml();
    assert!(text.contains("[family]") && text.contains("k_s = [60.0, 150.0]"), "{text}");
    assert_eq!(Family::from_toml_str(&text).unwrap(), family);
    // A file without the table is the family of its one scene; integer ends are fine.
    let plain = Family::from_toml_str("k_s = 200").unwrap();
    assert!(plain.is_fixed() && plain.base().k_s == 200.0);
    let ints = Family::from_toml_str("[family]\nk_s = [60, 150]").unwrap();
    assert_eq!((ints.ranges()[0].lo, ints.ranges()[0].hi), (60.0, 150.0));
}

fn err(text: &str) -> String {
    Family::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn bad_ranges_name_the_key() {
    let cases = [
        ("[family]\nsprings = [1.0, 2.0]", "`springs`", "unknown"),
        ("[family]\nrings = [10, 20]", "`rings`", "cannot vary"),
        ("[family]\nk_s = [150.0, 60.0]", "`k_s`", "lo <= hi"),
        ("[family]\nf_c = [nan, 20.0]", "`f_c`", "finite"),
        ("[family]\nk_n = [500.0, inf]", "`k_n`", "finite"),
        ("[family]\nk_s = [-10.0, 100.0]", "`k_s`", "1e-9 to 1e9"),
        ("[family]\nbolus_diameter = [2.0, 7.8]", "`bolus_diameter`", "length - thickness"),
        ("[family]\nbolus_z0 = [0.0, 9.0]", "`bolus_z0`", "[0, length]"),
        ("[family]\nbolus_z0 = [-1.0, 1.0]", "`bolus_z0`", "[0, length)"),
        ("[family]\nthickness = [0.2, 1.2]", "`thickness`", "< radius"),
        ("[family]\nk_s = 100.0", "`k_s`", "[lo, hi]"),
        ("[family]\nk_s = [1.0, 2.0, 3.0]", "`k_s`", "[lo, hi]"),
        ("[family]\nk_s = [\"soft\", 2.0]", "`k_s`", "numbers"),
        ("family = 3", "`family`", "table"),
        ("[family]\nk_n = [1000.0, 1e9]", "family", "safe step"),
        ("k_s = -1\n[family]\nf_c = [15.0, 40.0]", "`k_s`", "1e-9 to 1e9"),
    ];
    for (text, key, why) in cases {
        let e = err(text);
        assert!(e.contains(key) && e.contains(why), "{text:?} gave: {e}");
    }
    // Several ranges together: the thickness-radius constraint is checked at the corners.
    let e = err("[family]\nthickness = [0.3, 0.6]\nradius = [0.5, 1.0]");
    assert!(e.contains("`thickness`") && e.contains("radius = 0.5"), "{e}");
    // A plain scene read refuses a family file rather than ignoring its ranges.
    let e = Scene::from_toml_str("[family]\nk_s = [60.0, 150.0]").unwrap_err().to_string();
    assert!(e.contains("Family"), "{e}");
}

/// The shipped sick family: each draw has one silent neuron and one ring at
/// half force, their rings spread over the whole tube, fixed by the seed;
/// its TOML reads back as the same family.
#[test]
fn the_faulty_family_draws_one_silent_neuron_and_one_weak_ring() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/faulty.toml");
    let family = Family::from_file(&path).unwrap();
    assert_eq!(family.base(), &Scene::default());
    let a = draws(&family, 3, 400);
    assert_eq!(a, draws(&family, 3, 400), "same seed, same faults");
    let (mut silent, mut weak) = (vec![0; 20], vec![0; 20]);
    for scene in &a {
        scene.validate().unwrap();
        match &scene.faults[..] {
            [s, w] => {
                assert_eq!((s.neuron, s.muscle), (Some(plant::Neuron::Silent), None));
                assert_eq!((w.neuron, w.muscle), (None, Some(0.5)));
                silent[s.ring as usize] += 1;
                weak[w.ring as usize] += 1;
            }
            other => panic!("{other:?}"),
        }
    }
    for (k, (s, w)) in silent.iter().zip(&weak).enumerate() {
        assert!(*s > 5 && *w > 5, "ring {k}: silent {s}, weak {w} of 400 draws");
    }
    assert_eq!(Family::from_toml_str(&family.to_toml()).unwrap(), family);
    assert!(!family.is_fixed());
}

/// Drawn faults are checked as the scene's are, naming the family's entry
/// and its range; silent and stuck neurons that may meet are refused.
#[test]
fn bad_drawn_faults_name_the_entry_and_the_range() {
    let refused = |text: &str| Family::from_toml_str(text).unwrap_err().to_string();
    let beyond = refused("[family]\nfaults = [{ ring = [0, 20], neuron = \"silent\" }]");
    assert_eq!(
        beyond,
        "family key `faults`: entry 1 (ring [0, 20]): key `ring` = 20: must be 0 to 19 (the tube's rings)"
    );
    assert!(refused("[family]\nfaults = [{ ring = [5, 2], muscle = 0.5 }]").contains("needs lo <= hi"));
    assert!(refused("[family]\nfaults = [{ ring = [0, 3], muscle = 2 }]").contains("must be 0 to 1"));
    let meet = refused(
        "[family]\nfaults = [{ ring = [0, 9], neuron = \"silent\" }, { ring = [9, 19], neuron = \"stuck\" }]",
    );
    assert!(
        meet.contains("entry 1 (ring [0, 9]): may fall on a ring of the family's `faults` entry 2"),
        "{meet}"
    );
    let fixed = refused(
        "faults = [{ ring = 4, neuron = \"stuck\" }]\n[family]\nfaults = [{ ring = [0, 9], neuron = \"silent\" }]",
    );
    assert!(fixed.contains("the scene's `faults` entry 1"), "{fixed}");
    assert!(refused("[family]\nfaults = 3").contains("give an array of fault tables"));
    // Apart rings are fine, and a fixed fault stays in every draw.
    let apart = "faults = [{ ring = 12, neuron = \"stuck\" }]\n[family]\n\
                 faults = [{ ring = [0, 9], neuron = \"silent\" }]";
    let family = Family::from_toml_str(apart).unwrap();
    let one_ring = Family::from_toml_str("[family]\nfaults = [{ ring = [3, 3], muscle = 0.5 }]").unwrap();
    assert!(!one_ring.is_fixed(), "a draw on one ring still adds its fault to the base");
    assert_eq!(draws(&one_ring, 1, 1)[0].faults[0].ring, 3);
    for scene in draws(&family, 1, 50) {
        assert_eq!(scene.faults.len(), 2);
        assert!(scene.faults[1].ring <= 9);
    }
}
