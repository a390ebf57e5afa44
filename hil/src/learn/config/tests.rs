//! The settings' one declaration, read from every place a setting is given.

use super::*;
use plant::{Family, Scene, Sensor};

#[test]
fn side_state_spells_round_trip_and_reads_the_side_sensor() {
    let side = StateKind::parse("side:32").unwrap();
    assert_eq!(side, StateKind::SharedSide { edges: vec![32] });
    assert_eq!(
        (side.to_string(), StateKind::parse("side").unwrap().to_string()),
        ("side:32".into(), "side".into())
    );
    assert_eq!(side.space(20).map(|s| (s.count(), s.has_side())), Some((5, true)));
    assert_eq!(side.space(2), None);
    assert_eq!(
        (side.sensor(), StateKind::parse("shared:2,8").unwrap().sensor()),
        (Sensor::Side, Sensor::Firing)
    );
    assert!(StateKind::parse("side:3,3").unwrap().space(20).is_none());
}

#[test]
fn overrides_read_from_toml_name_the_bad_key_and_what_it_takes() {
    let table: toml::Table =
        "episodes = 30\nalpha = 1\nstate = \"side:32\"\nupdate = \"segment\"\nschedule = \"on_target\""
            .parse()
            .unwrap();
    let read = Overrides::from_table(&table).unwrap();
    assert_eq!(
        read,
        Overrides {
            episodes: Some(30),
            alpha: Some(1.0),
            state: Some(StateKind::SharedSide { edges: vec![32] }),
            update: Some(Update::Segment),
            schedule: Some(ScheduleKind::OnTarget),
            ..Overrides::default()
        }
    );
    let bad = |text: &str| Overrides::from_table(&text.parse().unwrap()).unwrap_err().to_string();
    let unknown = bad("episods = 3");
    assert!(unknown.contains("`episods`") && unknown.contains("episodes, epsilon_start"), "{unknown}");
    assert!(!unknown.contains("name"), "`name` is a settings file's, no override: {unknown}");
    let typed = bad("episodes = \"x\"");
    assert!(typed.starts_with("`episodes`: ") && typed.contains("1 ..= 4294967295"), "{typed}");
    let spelled = bad("state = \"ring\"");
    assert_eq!(
        spelled,
        "`state`: state `ring`: expected paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..]"
    );
    assert!(bad("state = 3").contains("side[:E1,E2..]"));
    assert!(bad("update = \"sarsa\"").contains("segment_sarsa_visits"));
    assert!(bad("schedule = \"target\"").contains("on_target_exp"));
    // Every override key of a settings file is one serde reads (a bad type, not unknown).
    for key in override_keys() {
        let e = bad(&format!("{key} = [[]]"));
        assert!(e.starts_with(&format!("`{key}`: ")), "{key}: {e}");
    }
}

#[test]
fn assignments_read_as_the_table_bare_words_too_and_the_command_line_wins() {
    let read = Overrides::from_assignments(&["state=side:32", "alpha = 0.5", "update=\"segment\""]).unwrap();
    let table: toml::Table = "state = \"side:32\"\nalpha = 0.5\nupdate = \"segment\"".parse().unwrap();
    assert_eq!(read, Overrides::from_table(&table).unwrap());
    for bad in ["alpha", "episodes=1\nstate=paper"] {
        let e = Overrides::from_assignments(&[bad]).unwrap_err();
        assert_eq!(e, ConfigError::Assignment(bad.into()));
    }
    let file = Overrides { episodes: Some(5), gamma: Some(0.5), ..Overrides::default() };
    let cli = Overrides { episodes: Some(7), ..Overrides::default() };
    assert_eq!(cli.over(file), Overrides { episodes: Some(7), gamma: Some(0.5), ..Overrides::default() });
    // Episodes keep the name; anything else makes it custom, the update included.
    let base = Config::named("segment").unwrap();
    assert_eq!(Overrides { episodes: Some(7), ..Overrides::default() }.apply(base.clone()).name, "segment");
    let sarsa = Overrides { update: Some(Update::SegmentSarsa), ..Overrides::default() }.apply(base);
    assert_eq!((sarsa.name.as_str(), sarsa.update), ("segment+custom", Update::SegmentSarsa));
}

#[test]
fn sensing_gives_the_scenes_the_state_s_sensor_and_keeps_the_ranges() {
    let family = Family::random_start(Scene::default());
    let side = Config::named("segment-sarsa-visits-side").unwrap();
    let sensed = side.sensing(&family).unwrap();
    assert_eq!(sensed.base().sensor, Sensor::Side);
    assert_eq!(sensed.ranges(), family.ranges());
    assert_eq!(Scene { sensor: Sensor::Firing, ..sensed.base().clone() }, *family.base());
    assert_eq!(side.sensing(&sensed).unwrap(), sensed, "idempotent");
    let dwell = Config::named("segment-sarsa-visits").unwrap();
    assert_eq!(dwell.sensing(&family).unwrap(), family, "a dwell space is untouched");
    let fixed = side.sensing(&Family::fixed(Scene::default())).unwrap();
    assert!(fixed.is_fixed() && fixed.base().sensor == Sensor::Side);
    assert_eq!(side.validate(20).unwrap().count(), 5);
    // One scene (simulate and pil on a table): the state's sensor; a one-bit state keeps the scene's.
    let side_scene = side.sensed(Scene::default());
    assert_eq!(side_scene, *sensed.base());
    assert_eq!(dwell.sensed(side_scene.clone()), side_scene);
}

/// Training gives the scenes the side sensor itself; evaluation sets drawn without it are
/// refused, by name.
#[test]
fn training_senses_the_scenes_and_refuses_sets_without_the_sensor() {
    let family = Family::fixed(Scene::default());
    let protocol = crate::learn::Protocol { test: 1, validation: 1 };
    let mut side = Config::named("segment-sarsa-visits-side").unwrap();
    side.episodes = 2;
    let unsensed = crate::learn::Evaluation::new(&family, protocol).unwrap();
    let err = crate::learn::train(&family, &unsensed, &side, 1, |_| {}).err().unwrap().to_string();
    assert!(err.contains("sensor = \"side\"") && err.contains("Config::evaluation"), "{err}");
    let evaluation = side.evaluation(&family, protocol).unwrap();
    assert_eq!(evaluation.test.starts[0].scene().sensor, Sensor::Side);
    let run = crate::learn::train(&family, &evaluation, &side, 1, |_| {}).unwrap();
    assert_eq!(run.family.base().sensor, Sensor::Side, "the provenance has the sensor");
    let set = side.episode_set(&family, 5, 1).unwrap();
    assert_eq!(set.starts[0].scene().sensor, Sensor::Side);
}

/// Every named configuration reads, validates on the paper's tube and has its own name; the
/// first is the default.
#[test]
fn named_configurations_read_validate_and_are_unique() {
    let names = config_names();
    assert_eq!(names.len(), 15);
    assert_eq!(Config::default_config().name, names[0]);
    for (i, name) in names.iter().enumerate() {
        let config = Config::named(name).unwrap();
        assert_eq!(config.name, *name);
        config.validate(20).unwrap();
        if !config.controller.is_central() {
            config.nodes(20).unwrap();
        }
        assert!(!names[..i].contains(name), "{name} twice");
    }
    assert_eq!(Config::named("no-such"), None);
}

/// Every declared setting has a flag spelling, help and a range that its default respects, and
/// an out-of-range value is refused by name with the range.
#[test]
fn every_setting_is_declared_with_help_and_range_and_checked() {
    let base = Config::default_config();
    for s in SETTINGS {
        assert!(!s.help.is_empty() && s.key.chars().all(|c| c.is_ascii_lowercase() || c == '_'), "{s:?}");
    }
    let bad = |text: &str| {
        let c = Overrides::from_assignments(&[text]).unwrap().apply(base.clone());
        c.validate(20).unwrap_err().to_string()
    };
    assert_eq!(bad("alpha=0"), "alpha 0: must be in (0, 1]");
    assert_eq!(bad("alpha_end=1.5"), "alpha_end 1.5: must be in [0, 1]");
    assert_eq!(bad("gamma=-0.1"), "gamma -0.1: must be in [0, 1]");
    assert_eq!(bad("decay=nan"), "decay NaN: must be in [0, 1]");
    assert_eq!(bad("episodes=0"), "episodes 0: must be 1 ..= 4294967295");
    assert_eq!(bad("tau=-1"), "tau -1: must be finite and > 0");
    let no_tau = Overrides::from_assignments(&["schedule=on_target_exp"]).unwrap().apply(base.clone());
    assert_eq!(no_tau.validate(20), Err(ConfigError::NoTau));
    let over = Overrides::from_assignments(&[format!("hold={}", u32::from(MAX_HOLD) + 1)]).unwrap_err();
    assert!(
        over.to_string().starts_with("`hold`: ") && over.to_string().contains(&format!("0 ..= {MAX_HOLD}")),
        "{over}"
    );
    let hold = Overrides::from_assignments(&[format!("hold={MAX_HOLD}")]).unwrap().apply(base);
    assert!(hold.validate(20).is_ok());
}

/// Where each learner setting goes: into the frames a learning run sends the controller
/// (`Setup`, and a `Start` a training episode or one `Schedule`), or nowhere on target.
/// The frames are written from the controller's own types (`Params`, `Exploration`, `Schedule`,
/// by the layout table in `controller::frame::schema`), not from this declaration: the
/// controller cannot see the host's settings. This table is the link, and the test below keeps
/// it true: a new setting fails it until it is placed, and a setting placed on the wire must
/// change the frames (one placed off it must not).
#[derive(Debug, PartialEq)]
enum Reaches {
    /// Changes the frames of a learning run.
    Wire,
    /// Read by the host alone (why).
    Host(&'static str),
}

/// Per setting: the assignments it is varied in (so that it has an effect), and its variation.
const PLACED: &[(&str, &[&str], &str, Reaches)] = &[
    ("state", &[], "side:8", Reaches::Wire),
    ("alpha", &[], "0.3", Reaches::Wire),
    ("alpha_end", &[], "0.01", Reaches::Wire),
    ("gamma", &[], "0.5", Reaches::Wire),
    ("episodes", &[], "30", Reaches::Wire),
    ("epsilon_start", &[], "0.5", Reaches::Wire),
    ("decay", &[], "0.5", Reaches::Wire),
    ("hold", &["update=one_step"], "3", Reaches::Wire),
    ("update", &[], "segment", Reaches::Wire),
    ("evaluations", &[], "4", Reaches::Host("greedy evaluations on the host's validation set")),
    ("schedule", &[], "on_target", Reaches::Wire),
    ("tau", &["schedule=on_target_exp", "tau=100"], "50", Reaches::Wire),
    ("controller", &[], "local", Reaches::Wire),
    ("rollouts", &[], "16", Reaches::Host("greedy episodes after the learning ones, run by the host")),
    ("rollout_rows", &["rollouts=4"], "visited", Reaches::Host("the rows of the host's rollout pass")),
    (
        "prior_visits",
        &[],
        "100",
        Reaches::Host("the host learner's starting visit counts; no frame loads counts into a target (pil runs named configurations, none sets it)"),
    ),
];

/// The requests of a learning run of `config` on 20 rings, encoded, as `pil` sends them.
fn learning_frames(config: &Config) -> Vec<Vec<u8>> {
    use controller::frame::{Frame, Message, MAX_FRAME};
    let space = config.validate(20).unwrap();
    let mut messages = vec![Message::Setup { space, seed: 3, topology: config.controller.topology() }];
    match config.schedule().unwrap() {
        Some(schedule) => messages.push(Message::Schedule { schedule }),
        None => messages.extend(
            (0..config.episodes).map(|e| crate::pil::client::start_message(Some(&config.episode(e)))),
        ),
    }
    messages
        .into_iter()
        .map(|msg| {
            let mut out = [0u8; MAX_FRAME];
            let n = Frame::new(0, msg).encode(&mut out);
            out[..n].to_vec()
        })
        .collect()
}

#[test]
fn every_learner_setting_is_placed_on_the_wire_or_on_the_host_and_is_where_it_says() {
    let placed: Vec<&str> = PLACED.iter().map(|p| p.0).collect();
    assert_eq!(placed, override_keys().collect::<Vec<_>>(), "place every setting in PLACED");
    for (key, context, value, reaches) in PLACED {
        let with = |more: &[String]| {
            let assignments: Vec<String> = ["episodes=60".to_string()]
                .into_iter()
                .chain(context.iter().map(|s| s.to_string()))
                .chain(more.iter().cloned())
                .collect();
            Overrides::from_assignments(&assignments).unwrap().apply(Config::default_config())
        };
        let (base, varied) = (with(&[]), with(&[format!("{key}={value}")]));
        assert_ne!(base, varied, "{key}={value} changes nothing in the configuration");
        let moved = learning_frames(&base) != learning_frames(&varied);
        assert_eq!(
            moved,
            *reaches == Reaches::Wire,
            "{key}={value}: placed {reaches:?}, but the frames moved: {moved}"
        );
    }
}
