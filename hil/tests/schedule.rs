//! The on-target schedule (`controller::Schedule`, f32 and `micromath`) against the host's f64
//! schedule, episode by episode, in LSB of the bus formats (epsilon: 2^-16; alpha: I8F24, 2^-24).
//! The numbers are the ones docs/firmware.md states; run with `--nocapture` to see them.

use controller::{DefaultFixed, Epsilon, QValue};
use hil::learn::{Config, ConfigError, ScheduleKind};

/// Largest |difference| in LSB over `episodes`, the episode where it is, and how many differ.
fn compare(episodes: u32, a: impl Fn(u32) -> i64, b: impl Fn(u32) -> i64) -> (u64, u32, u32) {
    let mut worst = (0, 0, 0);
    for e in 0..episodes {
        let d = a(e).abs_diff(b(e));
        if d > worst.0 {
            (worst.0, worst.1) = (d, e);
        }
        worst.2 += u32::from(d != 0);
    }
    worst
}

fn on_target(mut config: Config, kind: ScheduleKind, tau: Option<f64>) -> Config {
    config.schedule = kind;
    config.tau = tau;
    config.validate(20).expect("a valid configuration");
    config
}

#[test]
fn linear_on_target_is_within_one_lsb_of_the_hosts_f64() {
    for name in ["segment-sarsa-visits", "segment-sarsa", "paper", "paper-slow"] {
        let host = Config::named(name).unwrap();
        let target = on_target(host.clone(), ScheduleKind::OnTarget, None);
        let n = host.episodes;
        let (worst, at, differ) = compare(
            n,
            |e| i64::from(host.episode(e).epsilon.bits()),
            |e| i64::from(target.episode(e).epsilon.bits()),
        );
        let bits = |x: f64| i64::from(<DefaultFixed as QValue>::from_f64(x).to_bits());
        let (alpha_worst, alpha_at, alpha_differ) =
            compare(n, |e| bits(host.alpha_at(e)), |e| bits(target.episode(e).alpha));
        eprintln!(
            "{name}: epsilon linear over {} of {n}: max {worst} LSB (episode {at}), {differ} episodes differ; \
             alpha {} -> {}: max {alpha_worst} LSB of I8F24 (episode {alpha_at}), {alpha_differ} differ",
            host.decay, host.alpha, host.alpha_end
        );
        assert!(worst <= 1, "{name}: epsilon {worst} LSB apart at episode {at}");
        assert!(alpha_worst <= 1, "{name}: alpha {alpha_worst} LSB apart at episode {alpha_at}");
        // The host default stays the host's own f64 schedule.
        assert_eq!(host.schedule, ScheduleKind::Host);
        assert_eq!(host.episode(n / 3).epsilon, host.epsilon(n / 3));
    }
}

#[test]
fn exponential_with_micromath_against_f64_exp() {
    let base = Config::default_config();
    let mut worst_of_all = 0;
    for tau in [500.0, 2000.0, 5000.0] {
        let target = on_target(base.clone(), ScheduleKind::OnTargetExp, Some(tau));
        let n = target.episodes;
        let f64_bits = |e: u32| i64::from(Epsilon::from_f64((-f64::from(e) / tau).exp()).bits());
        let (worst, at, differ) = compare(n, f64_bits, |e| i64::from(target.episode(e).epsilon.bits()));
        let relative = worst as f64 / f64_bits(at).max(1) as f64;
        eprintln!(
            "exp(-e/{tau}) over {n} episodes: max {worst} LSB (episode {at}, {:.2e} relative), \
             {differ} of {n} episodes differ",
            relative
        );
        worst_of_all = worst_of_all.max(worst);
        // micromath's exp is a 4-term series on what its range reduction leaves, up to |x| = ln 2
        // (x^5/120 ~ 1.4e-3 there, more with the f32 steps): worst where epsilon = 1/2, measured
        // 78 LSB = 2.4e-3 relative at every tau (not the 1e-3 of micromath's own tests).
        assert!(
            worst <= 80 && relative < 2.5e-3,
            "tau {tau}: {worst} LSB at episode {at}, {relative} relative"
        );
        // Decreasing and from 1: what a decay schedule must be.
        assert_eq!(target.episode(0).epsilon, Epsilon::ONE);
        assert!((1..n).all(|e| target.episode(e).epsilon <= target.episode(e - 1).epsilon));
    }
    assert!(worst_of_all > 0, "a 4-term series is not f64's exp: something else ran");
}

#[test]
fn the_sil_schedule_is_the_controllers() {
    let config = on_target(Config::named("segment-sarsa").unwrap(), ScheduleKind::OnTargetExp, Some(1500.0));
    let schedule = config.schedule().unwrap().unwrap();
    for e in [0, 1, 999, 5000, 9999] {
        let plan = config.episode(e);
        assert_eq!(plan.epsilon, schedule.epsilon(e));
        assert_eq!(plan.params::<DefaultFixed>(), schedule.params(e), "the bits the target computes");
        assert_eq!(plan.exploration, schedule.exploration());
    }
}

#[test]
fn bad_schedule_settings_are_clear_errors() {
    let mut c = Config::default_config();
    c.schedule = ScheduleKind::OnTargetExp;
    let missing = c.validate(20).unwrap_err();
    assert_eq!(missing, ConfigError::NoTau);
    assert!(missing.to_string().contains("needs tau, finite and > 0"), "{missing}");
    for tau in [0.0, -3.0, f64::NAN, 1e300] {
        c.tau = Some(tau);
        let err = c.validate(20).unwrap_err();
        assert!(matches!(err, ConfigError::Range { key: "tau", .. }), "tau {tau}: {err:?}");
        assert!(err.to_string().ends_with("must be finite and > 0"), "{err}");
    }
    let syntax = ScheduleKind::parse("target").unwrap_err();
    assert!(syntax.to_string().contains("host | on_target | on_target_exp"), "{syntax}");
    assert_eq!(ScheduleKind::parse("on-target"), Ok(ScheduleKind::OnTarget));
}

#[test]
fn a_settings_file_selects_the_on_target_schedule() {
    let dir = std::env::temp_dir().join(format!("peristalsis-schedule-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("exp.toml");
    std::fs::write(&file, "schedule = \"on_target_exp\"\ntau = 2000\n").unwrap();
    let c = Config::from_file(&file).unwrap();
    assert_eq!((c.schedule, c.tau), (ScheduleKind::OnTargetExp, Some(2000.0)));
    assert_eq!(c.name, "segment-sarsa-visits-side-08-rollout+custom", "not the default any more");
    assert!(c.schedule().unwrap().is_some());
    std::fs::write(&file, "schedule = \"device\"\n").unwrap();
    // As the CLI prints it: the file, then the setting and why.
    let e = format!("{:#}", anyhow::Error::from(Config::from_file(&file).unwrap_err()));
    assert!(e.contains("schedule `device`") && e.contains("host | on_target | on_target_exp"), "{e}");
    // The default configuration serializes as before: no schedule keys.
    let json = serde_json::to_string(&Config::default_config()).unwrap();
    assert!(!json.contains("schedule") && !json.contains("tau"), "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}
