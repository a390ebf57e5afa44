//! Property tests (proptest) of the scene parser: any text, any key = value,
//! any override gives a scene that validates or an error naming the problem;
//! never a panic. Accepted scenes build a plant or are refused, and a few
//! steps give finite numbers or a blow-up error.

use plant::{Oesophagus, Scene, SCENE_KEYS};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-1e7f64..1e7).prop_map(|v| format!("{v}")),
        (-10i64..100_000).prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("\"verlet\"".to_string()),
        Just("\"tether_exact\"".to_string()),
        Just("\"substep\"".to_string()),
        Just("\"allow\"".to_string()),
        Just("true".to_string()),
        Just("[1, 2]".to_string()),
        "[a-z_\"=\\[\\]{}0-9.]{0,12}",
    ]
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(SCENE_KEYS.to_vec()).prop_map(str::to_string),
        1 => "[a-z_]{1,12}",
    ]
}

/// The error names one of the keys given, or (a constraint between keys)
/// another scene key with its allowed range.
fn names_a_key<'a>(message: &str, given: impl IntoIterator<Item = &'a str>) -> bool {
    given.into_iter().chain(SCENE_KEYS).any(|k| message.contains(&format!("`{k}`")))
}

/// Builds the plant when it is small enough to be quick, and runs it briefly.
fn exercise(scene: &Scene) {
    scene.validate().expect("an accepted scene validates");
    if u64::from(scene.rings) * u64::from(scene.particles_per_ring) > 4000 || scene.substeps > 64 {
        return;
    }
    let scene = Scene { steps: scene.steps.min(5), ..scene.clone() };
    if let Ok(mut plant) = Oesophagus::new(&scene) {
        // `unsafe_step = "substep"` may have raised the substeps (up to
        // 100000): stepping such a plant is correct but slow, so stop here.
        if plant.scene().substeps > 64 {
            return;
        }
        for _ in 0..scene.steps {
            match plant.step(controller::ActuatorWord::RELAXED.with(0).with(1)) {
                Ok(o) => assert!(o.dz.is_finite()),
                Err(e) => {
                    assert!(e.to_string().starts_with("blow-up at control step"));
                    break;
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn any_text_parses_or_errs(text in "\\PC{0,80}") {
        if let Ok(scene) = Scene::from_toml_str(&text) {
            exercise(&scene);
        }
    }

    #[test]
    fn any_assignments_parse_or_name_the_key(pairs in proptest::collection::vec((key(), value()), 1..5)) {
        let text: String = pairs.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
        match Scene::from_toml_str(&text) {
            Ok(scene) => exercise(&scene),
            Err(e) => {
                let message = e.to_string();
                prop_assert!(names_a_key(&message, pairs.iter().map(|(k, _)| k.as_str())) || message.starts_with("scene:"), "{message} for {text}");
            }
        }
    }

    #[test]
    fn any_override_applies_or_errs(k in key(), v in value()) {
        match Scene::default().with_override(&format!("{k}={v}")) {
            Ok(scene) => exercise(&scene),
            Err(e) => prop_assert!(names_a_key(&e.to_string(), [k.as_str()]) || e.to_string().contains("key=value"), "{e}"),
        }
    }
}
