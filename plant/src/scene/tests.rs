//! The scene's own tests: defaults, the file format, validation's messages,
//! and the declarations against the struct.

use super::*;
use std::path::Path;

#[test]
fn default_is_the_papers_table_and_valid() {
    let s = Scene::default();
    s.validate().unwrap();
    assert_eq!((s.rings, s.particles_per_ring, s.steps), (20, 24, 400));
    assert!((s.bolus_z0 - 4.2).abs() < 1e-12);
    assert!((s.ring_z(10) - s.bolus_z0).abs() < 1e-12);
}

#[test]
fn toml_round_trips_and_partial_files_fill_defaults() {
    let s = Scene::default();
    assert_eq!(Scene::from_toml_str(&s.to_toml()).unwrap(), s);
    let t = Scene::from_toml_str("k_s = 200\nsubsteps = 4").unwrap();
    assert_eq!((t.k_s, t.substeps, t.rings), (200.0, 4, 20));
}

fn err(r: Result<Scene, SceneError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn bad_scenes_name_the_key_and_range() {
    let s = Scene::default();
    assert!(err(s.with_override("particle_mass=-1")).contains("`particle_mass`"));
    let wide = err(s.with_override("rings=1025"));
    assert!(wide.contains("`rings`") && wide.contains("5 to 1024") && wide.contains("bus words"), "{wide}");
    assert!(s.with_override("rings=1024").is_ok() && s.with_override("rings=40").is_ok());
    let long = Scene { rings: 1025, ..s.clone() };
    assert!(long.validate_open_loop().is_ok());
    let too_long = Scene { rings: MAX_OPEN_LOOP_RINGS + 1, ..s.clone() };
    assert!(too_long.validate_open_loop().unwrap_err().to_string().contains("5 to 65536"));
    assert!(err(s.with_override("bolus_diameter=7.8")).contains("`bolus_diameter`"));
    assert!(err(s.with_override("bolus_z0=8")).contains("[0, length)"));
    assert!(err(s.with_override("k_n=nan")).contains("`k_n`"));
    assert!(err(s.with_override("dt=inf")).contains("`dt`"));
    assert!(err(s.with_override("thickness=1.5")).contains("`thickness`"));
    assert!(err(s.with_override("rings=2.5")).contains("`rings`"));
    assert!(err(s.with_override("rings=-3")).contains("`rings`"));
    assert!(err(s.with_override("springs=3")).contains("unknown scene key `springs`"));
    assert!(err(s.with_override("k_s")).contains("key=value"));
    assert!(err(s.with_override("k_s=abc")).contains("`k_s`"));
    assert!(err(Scene::from_toml_str("k_s = [")).starts_with("scene:"));
    assert!(err(Scene::from_toml_str("mass = 3")).contains("unknown scene key `mass`"));
    assert!(err(Scene::from_toml_str("k_s = \"stiff\"")).contains("`k_s`"));
    assert!(err(s.with_override("k_s=200\nunsafe_step=\"allow\"")).contains("one line"));
    assert!(err(s.with_override("k_s=200 unsafe_step=3")).contains("`k_s`"));
    assert!(err(s.with_override("length=1e308")).contains("`length`"));
    assert!(err(s.with_override("radius=1e308")).contains("`radius`"));
    assert!(err(s.with_override("thickness=1e-300")).contains("`thickness`"));
    assert!(err(s.with_override("particle_mass=1e308")).contains("`particle_mass`"));
}

#[test]
fn overrides_are_validated_together_in_any_order() {
    let s = Scene::default();
    // length 4 alone is too short for the default start (4.2); with the start moved it is fine.
    assert!(s.with_overrides(&["length=4"]).is_err());
    let a = s.with_overrides(&["length=4", "bolus_z0=2"]).unwrap();
    let b = s.with_overrides(&["bolus_z0=2", "length=4"]).unwrap();
    assert_eq!(a, b);
    assert_eq!((a.length, a.bolus_z0), (4.0, 2.0));
    // A later value of the same key wins.
    assert_eq!(s.with_overrides(&["k_s=50", "k_s=60"]).unwrap().k_s, 60.0);
}

#[test]
fn the_sensor_key_is_optional_and_named_when_bad() {
    let s = Scene::default();
    assert!(!s.to_toml().contains("sensor ="), "the default scene prints as before");
    let side = s.with_override("sensor=side").unwrap();
    assert_eq!(side.sensor, Sensor::Side);
    assert!(side.to_toml().contains("sensor = \"side\""));
    assert_eq!(Scene::from_toml_str(&side.to_toml()).unwrap(), side);
    assert_eq!(Scene::from_toml_str("sensor = \"firing\"").unwrap(), s);
    assert!(err(s.with_override("sensor=mask")).contains("`sensor`"));
}

#[test]
fn scene_files_are_read_with_a_size_cap() {
    let e = Scene::from_file(Path::new("/dev/zero")).unwrap_err();
    let cause = std::error::Error::source(&e).map(ToString::to_string).unwrap_or_default();
    assert!(
        matches!(
            e,
            SceneError::File { source: FileError::Read(crate::capped::CappedReadError::TooLarge { .. }), .. }
        ),
        "{e:?}"
    );
    assert_eq!(cause, "larger than 1048576 bytes, the most this file may hold");
}

#[test]
fn the_default_start_is_the_centre_of_ring_n_over_2_to_the_bit() {
    let s = Scene::default();
    assert_eq!(s.bolus_z0.to_bits(), s.ring_z(s.rings / 2).to_bits());
}

#[test]
fn the_declarations_are_the_fields_in_file_order() {
    // Every field serialises (sensor and sensing only when not the default), in declaration order.
    let side = Scene { sensor: Sensor::Side, sensing: crate::Sensing::Peaks, ..Scene::default() };
    assert!(!Scene::default().to_toml().contains("sensing"), "the default is left out");
    let table = toml::Table::try_from(&side).unwrap();
    let fields: Vec<&str> = table.keys().map(String::as_str).collect();
    let text = side.to_toml();
    let printed: Vec<&str> = text.lines().filter_map(|l| l.split(" = ").next()).collect();
    assert_eq!(printed, SCENE_KEYS);
    let mut sorted = SCENE_KEYS.to_vec();
    sorted.sort_unstable();
    assert_eq!(fields, sorted);
    for key in KEYS {
        let value = side.value(key.name).unwrap();
        assert_eq!(key.range.is_word(), matches!(value, Value::Word(_)), "{}", key.name);
        // Only real keys vary in a family, and every real one may.
        assert_eq!(key.family, matches!(value, Value::Real(_)), "{}", key.name);
        assert!(!key.help.is_empty() && !key.help.contains('\n'), "{}", key.name);
    }
    assert_eq!(FAMILY_KEYS.len(), 13);
    assert!(side.clone().real_mut("rings").is_none());
    assert_eq!(side.clone().real_mut("k_s").map(|v| *v), Some(100.0));
}

#[test]
fn every_word_of_a_word_key_reads() {
    for key in KEYS {
        if let Range::Word(words) = key.range {
            for word in words {
                let scene = Scene::default().with_override(&format!("{}={word}", key.name)).unwrap();
                assert_eq!(scene.value(key.name), Some(Value::Word(word)));
            }
        }
    }
}

#[test]
fn a_file_error_keeps_its_cause_as_the_source() {
    let dir = std::env::temp_dir().join(format!("plant-scene-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "k_s = -1\n").unwrap();
    let e = Scene::from_file(&path).unwrap_err();
    assert_eq!(e.to_string(), format!("scene file {}", path.display()));
    let cause = std::error::Error::source(&e).unwrap().to_string();
    assert!(cause.starts_with("scene key `k_s` = -1: must be"), "{cause}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene with `[[bolus]]` tables prints without the shorthand it does not
/// read, reads back equal, and refuses a shorthand value that would be dropped.
#[test]
fn tables_replace_the_shorthand_in_and_out() {
    let text = "rings = 32\nlength = 12.8\n[[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 3.4\n";
    let s = Scene::from_toml_str(text).unwrap();
    let printed = s.to_toml();
    assert!(!printed.contains("bolus_z0") && printed.contains("[[bolus]]"), "{printed}");
    assert_eq!(Scene::from_toml_str(&printed).unwrap(), s);
    for key in ["bolus_z0=3.0", "bolus_mass=2.0", "bolus_diameter=2.0"] {
        let e = s.with_override(key).unwrap_err().to_string();
        assert!(e.contains("[[bolus]] tables") && e.contains(key.split('=').next().unwrap()), "{e}");
    }
    assert!(Scene::from_toml_str(&format!("bolus_z0 = 3.0\n{text}")).is_err());
}

/// `to_toml` leaves the shorthand out in the serializer; its text is the one
/// the earlier text filter gave (the derived TOML less the shorthand's
/// top-level lines when there are tables), for the default, every scene (and
/// family base) in plant/scenes, and tables with the optional words set.
#[test]
fn to_toml_is_the_derived_text_less_the_shorthand_lines() {
    fn filtered(s: &Scene) -> String {
        let text = toml::to_string(s).unwrap();
        if s.bolus.is_empty() {
            return text;
        }
        let mut top = true;
        let mut kept = String::new();
        for line in text.lines() {
            top &= !line.starts_with('[');
            if !(top
                && ["bolus_diameter", "bolus_mass", "bolus_z0"]
                    .contains(&line.split('=').next().unwrap().trim()))
            {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        kept
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut scenes = vec![Scene::default()];
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        scenes.push(match Scene::from_file(&path) {
            Err(SceneError::File { .. }) => crate::Family::from_file(&path).unwrap().base().clone(),
            read => read.unwrap(),
        });
    }
    let tables = scenes.iter().filter(|s| s.bolus.len() > 1).count();
    assert!(scenes.len() >= 5 && tables >= 1, "{} scenes, {tables} with several boluses", scenes.len());
    let last = scenes.last().unwrap().clone();
    scenes.push(Scene { sensor: Sensor::Side, sensing: crate::Sensing::Peaks, ..last });
    for s in &scenes {
        let text = s.to_toml();
        assert_eq!(text, filtered(s));
        assert_eq!(text.contains("bolus_z0"), s.bolus.is_empty(), "{text}");
    }
}

/// `[units]` reads from a file and from `--set` alike, round-trips through
/// the scene's TOML (a scene without it has none), and is refused naming the
/// key when a value is not a positive finite number.
#[test]
fn units_round_trip_and_bad_ones_are_named() {
    let text = "[units]\nlength = 0.01\ntime = 0.25\nmass = 0.0004\n";
    let from_file = Scene::from_toml_str(text).unwrap();
    let from_set =
        Scene::default().with_override("units={ length = 0.01, time = 0.25, mass = 0.0004 }").unwrap();
    assert_eq!(from_file, from_set);
    assert_eq!(Scene::from_toml_str(&from_file.to_toml()).unwrap(), from_file);
    assert!(!Scene::default().to_toml().contains("units"));
    let units = from_file.units.unwrap();
    assert_eq!(units.velocity(), 0.01 / 0.25);
    assert_eq!(units.pressure(), 0.0004 * 0.01 / (0.25 * 0.25) / (0.01 * 0.01));
    let bad =
        Scene::from_toml_str("[units]\nlength = 0.01\ntime = 0.25\nmass = inf\n").unwrap_err().to_string();
    assert_eq!(bad, "scene key `[units] mass` = inf: must be a positive finite number (kg per reduced unit)");
    let unknown = Scene::from_toml_str("[units]\nlength = 1\ntime = 1\nmass = 1\ncharge = 1\n").unwrap_err();
    assert!(unknown.to_string().contains("unknown field `charge`"), "{unknown}");
}
