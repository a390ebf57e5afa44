//! Training on one restarted plant (`train`, `train_from`) learns exactly what training on a plant
//! built anew for every episode (`train_on` with the native start itself) learns, bit for bit.

use hil::learn::{train_from, train_on, Config, Protocol, Run};
use plant::{Family, Scene};

/// The parts of a run the training episodes decide, reals as bits.
fn learned(run: &Run) -> String {
    let curve: Vec<u64> = run.curve.iter().map(|r| r.to_bits()).collect();
    format!(
        "{curve:?} {:?} {:?} {} {}",
        run.tables,
        run.visits,
        run.machine_dz.to_bits(),
        run.final_dz.to_bits()
    )
}

/// Random starts (the default family: only the start changes, the restart keeps the set-up), a
/// family that varies the tether stiffness too (every restart builds anew) and one that varies
/// the sensor threshold (read live, set-up kept); from zeros and from a warm table.
#[test]
fn a_restarted_plant_trains_as_a_plant_built_every_episode() {
    let mut config = Config::default_config();
    config.episodes = 24;
    let base = Scene::default();
    let families = [
        Family::random_start(base.clone()),
        Family::new(base.clone(), &[("bolus_z0", 0.0, 8.0), ("k_s", 80.0, 120.0)]).unwrap(),
        Family::new(base.clone(), &[("bolus_z0", 0.0, 8.0), ("sensor_threshold", 0.01, 0.05)]).unwrap(),
    ];
    let protocol = Protocol { test: 2, validation: 2 };
    for family in &families {
        let evaluation = config.evaluation(family, protocol).unwrap();
        let restarted = train_from(family, &evaluation, &config, 3, None, |_| {}).unwrap();
        let built = train_on(family, &evaluation, &config, 3, None, |_| {}, Ok).unwrap();
        assert_eq!(learned(&restarted), learned(&built), "{:?}", family.ranges());
        assert!(restarted.curve.iter().any(|&r| r != restarted.curve[0]), "the episodes differ");
        let init = Some(&restarted.tables);
        let warm = train_from(family, &evaluation, &config, 4, init, |_| {}).unwrap();
        let warm_built = train_on(family, &evaluation, &config, 4, init, |_| {}, Ok).unwrap();
        assert_eq!(learned(&warm), learned(&warm_built), "warm, {:?}", family.ranges());
    }
}

/// `prior_visits`: every entry counted as updated that often before the run. So many that
/// `C/(C+n)` is below alpha make the visits rate the constant alpha from the first update on: a
/// warm run under `segment_sarsa_visits` with 65535 prior visits learns exactly what
/// `segment_sarsa` at the same alpha learns, and without them (every first update takes the
/// whole target) something else; for the central and the local learner.
#[test]
fn prior_visits_make_a_warm_start_take_the_floor_rate() {
    let family = Family::random_start(Scene::default());
    for name in ["segment-sarsa-visits-side-08", "local"] {
        let mut config = Config::named(name).unwrap();
        config.episodes = 24;
        let protocol = Protocol { test: 2, validation: 2 };
        let evaluation = config.evaluation(&family, protocol).unwrap();
        let frozen = train_from(&family, &evaluation, &config, 3, None, |_| {}).unwrap();
        let warm = |update: &str, prior: &str| {
            let set =
                [format!("update={update}"), format!("prior_visits={prior}"), "epsilon_start=0.2".into()];
            let config = hil::learn::Overrides::from_assignments(&set).unwrap().apply(config.clone());
            assert_eq!(config.prior_visits.to_string(), prior);
            train_from(&family, &evaluation, &config, 4, Some(&frozen.tables), |_| {}).unwrap()
        };
        let constant = warm("segment_sarsa", "0");
        let floor = warm("segment_sarsa_visits", "65535");
        let fresh = warm("segment_sarsa_visits", "0");
        assert_eq!(format!("{:?}", floor.tables), format!("{:?}", constant.tables), "{name}");
        assert_ne!(format!("{:?}", fresh.tables), format!("{:?}", constant.tables), "{name}");
        assert_ne!(format!("{:?}", floor.tables), format!("{:?}", frozen.tables), "{name}: it learnt");
    }
}

/// A warm start with the visit counts its run ended with (`train_continued`) goes on as that
/// run would have: on one scene, greedy (epsilon 0, so the exploration RNG decides nothing)
/// at a constant alpha, 6 episodes then 6 more from the 6's tables and counts learn exactly
/// what 12 episodes learn; the same warm start without the counts (every entry's first
/// update taking the whole target again) learns something else.
#[test]
fn a_warm_start_with_its_visit_counts_continues_the_run() {
    let family = Family::fixed(Scene::default());
    let mut config = Config::default_config();
    config.epsilon_start = 0.0;
    // The learning continues; a rollout pass ends a run (its choice would sit between the halves).
    config.rollouts = 0;
    let protocol = Protocol { test: 1, validation: 1 };
    let evaluation = config.evaluation(&family, protocol).unwrap();
    let run = |episodes: u32, init: Option<&Run>, carried: bool| {
        let config = Config { episodes, ..config.clone() };
        match init {
            Some(first) if carried => {
                let visits = first.entry_visits.as_deref().unwrap();
                hil::learn::train_continued(&family, &evaluation, &config, 5, (&first.tables, visits), |_| {})
            }
            Some(first) => train_from(&family, &evaluation, &config, 5, Some(&first.tables), |_| {}),
            None => train_from(&family, &evaluation, &config, 5, None, |_| {}),
        }
        .unwrap()
    };
    let (whole, first) = (run(12, None, false), run(6, None, false));
    let continued = run(6, Some(&first), true);
    assert_eq!(format!("{:?}", continued.tables), format!("{:?}", whole.tables));
    assert_eq!(continued.entry_visits, whole.entry_visits);
    let bits = |c: &[f64]| c.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&continued.curve), bits(&whole.curve[6..]));
    let restarted = run(6, Some(&first), false);
    assert_ne!(format!("{:?}", restarted.tables), format!("{:?}", whole.tables), "the counts matter");
}
