//! Stiff and extreme scenes (the report's sweep, shortened): each is stable,
//! refused by the step check, substepped, or stopped by blow-up detection
//! with the step and the cause. Never a silent NaN.

use controller::{ActuatorWord, SensorWord, Window};
use plant::{Cause, Oesophagus, PlantError, Scene, StepEstimate};

const STEPS: u32 = 60;

fn scene(overrides: &[&str]) -> Scene {
    let steps = format!("steps={STEPS}");
    overrides.iter().chain([&steps.as_str()]).fold(Scene::default(), |s, o| s.with_override(o).unwrap())
}

#[derive(Debug, PartialEq)]
enum Kind {
    Stable { substeps: u32 },
    Refused,
    Stopped,
}

/// Runs the human window for the episode; checks every number that comes out.
fn run(scene: &Scene) -> (Kind, String) {
    let mut plant = match Oesophagus::new(scene) {
        Ok(p) => p,
        Err(e @ PlantError::UnsafeStep { .. }) => {
            let message = e.to_string();
            assert!(
                message.contains("safe step") && message.contains("set `substeps` to at least"),
                "{message}"
            );
            return (Kind::Refused, message);
        }
        Err(e) => panic!("{e}"),
    };
    let mut sensor = plant.sense();
    for _ in 0..scene.steps {
        match plant.step(Window::HUMAN.actuate(sensor, scene.rings)) {
            Ok(o) => {
                assert!(o.dz.is_finite());
                sensor = o.sensor;
            }
            Err(e) => {
                let message = e.to_string();
                assert!(message.starts_with("blow-up at control step"), "{message}");
                // Stopped for good: the next step says the same, and nothing is NaN-valued on the way out.
                assert_eq!(plant.step(ActuatorWord::RELAXED).unwrap_err(), e);
                return (Kind::Stopped, message);
            }
        }
    }
    let e = plant.energy().total();
    assert!(e.is_finite() && plant.bolus_position().iter().all(|c| c.is_finite()));
    (Kind::Stable { substeps: plant.scene().substeps }, String::new())
}

fn substep(overrides: &[&str]) -> (Kind, String) {
    let mut o = overrides.to_vec();
    o.push("unsafe_step=substep");
    run(&scene(&o))
}

#[test]
fn stiffness_sweeps_are_stable_or_refused_and_always_run_substepped() {
    for key in ["k_n", "k_s"] {
        for v in ["1e1", "1e2", "1e3", "1e4", "1e5", "1e6"] {
            let set = format!("{key}={v}");
            let (given, _) = run(&scene(&[&set]));
            let (sub, message) = substep(&[&set]);
            let needed = StepEstimate::of(&scene(&[&set])).substeps_needed(0.025);
            eprintln!("{set}: as given {given:?}, substep {sub:?} (needed {needed}) {message}");
            match given {
                Kind::Stable { substeps } => assert_eq!(substeps, 1),
                Kind::Refused => assert!(needed > 1),
                Kind::Stopped => panic!("{set}: a step the check passed blew up"),
            }
            assert_eq!(sub, Kind::Stable { substeps: needed.max(1) as u32 }, "{set}");
        }
    }
    // The stiffest are refused as given, naming the limit.
    let (kind, message) = run(&scene(&["k_s=1e6"]));
    assert_eq!(kind, Kind::Refused);
    assert!(message.contains("sqrt(k_s/m) = 1.0000e3") && message.contains("at least 18"), "{message}");
}

#[test]
fn an_unsafe_step_that_is_allowed_blows_up_with_step_and_cause() {
    let s = scene(&["k_s=1e6", "unsafe_step=allow"]);
    let mut plant = Oesophagus::new(&s).unwrap();
    assert!(!plant.step_check().safe);
    let mut sensor = plant.sense();
    let mut stopped = None;
    for _ in 0..s.steps {
        match plant.step(Window::HUMAN.actuate(sensor, s.rings)) {
            Ok(o) => sensor = o.sensor,
            Err(e) => {
                stopped = Some(e);
                break;
            }
        }
    }
    let e = stopped.expect("k_s = 1e6 at one substep must blow up");
    assert!(e.step >= 1 && e.step <= 10 && e.substep == 1, "{e}");
    assert!(
        matches!(
            e.cause,
            Cause::Runaway { .. } | Cause::AxisCrossing { .. } | Cause::MembraneNotFinite { .. }
        ),
        "{e}"
    );
    assert_eq!(plant.fault(), Some(&e));
}

#[test]
fn step_reports_the_cause_instead_of_returning_nan() {
    let s = scene(&["bolus_mass=0.1", "unsafe_step=allow"]);
    let mut plant = Oesophagus::new(&s).unwrap();
    let mut sensor = plant.sense();
    let mut error = None;
    for _ in 0..s.steps {
        match plant.step(Window::HUMAN.actuate(sensor, s.rings)) {
            Ok(o) => sensor = o.sensor,
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        }
    }
    let error = error.expect("a bolus of mass 0.1 at the default step blows up");
    assert!(error.contains("blow-up at control step"), "{error}");
    assert!(plant.bolus_position().z.is_finite() || plant.fault().is_some());
}

#[test]
fn contraction_force_sweep() {
    for v in ["0", "1", "20", "100"] {
        assert_eq!(run(&scene(&[&format!("f_c={v}")])).0, Kind::Stable { substeps: 1 }, "f_c={v}");
    }
    // f_c = 1000 pulls a ring's particles through the axis: the same step at
    // every step size, so it is the model's physics, reported as such.
    let at = |substeps: &str| {
        let (kind, message) = run(&scene(&["f_c=1000", "unsafe_step=allow", substeps]));
        assert_eq!(kind, Kind::Stopped);
        assert!(message.contains("crossed the axis"), "{message}");
        message.split_whitespace().nth(4).unwrap().to_string()
    };
    assert_eq!(at("substeps=2"), at("substeps=8"));
}

#[test]
fn bolus_diameter_sweep() {
    // Below the lumen (inner diameter 2 (R - h/2) = 1.6): no contact, no neuron fires,
    // the window then contracts nothing and the bolus stays.
    for d in ["0.5", "1.2", "1.59"] {
        let s = scene(&[&format!("bolus_diameter={d}")]);
        let mut plant = Oesophagus::new(&s).unwrap();
        for _ in 0..s.steps {
            let o = plant.step(Window::HUMAN.actuate(plant.sense(), s.rings)).unwrap();
            assert_eq!(o.sensor, SensorWord::NONE, "bolus_diameter={d}");
            assert_eq!(o.dz, 0.0);
        }
    }
    for d in ["2.5", "4", "6", "7.5"] {
        let (kind, message) = substep(&[&format!("bolus_diameter={d}")]);
        assert!(
            matches!(kind, Kind::Stable { .. } | Kind::Stopped),
            "bolus_diameter={d}: {kind:?} {message}"
        );
    }
    // Beyond length - thickness a scene is invalid, naming the key.
    let e = Scene::default().with_override("bolus_diameter=7.7").unwrap_err().to_string();
    assert!(e.contains("`bolus_diameter`"), "{e}");
}

#[test]
fn bolus_mass_and_damping_sweeps() {
    for v in ["0.1", "1", "12", "100", "1000"] {
        let set = format!("bolus_mass={v}");
        assert!(matches!(substep(&[&set]).0, Kind::Stable { .. }), "{set}");
    }
    assert_eq!(run(&scene(&["bolus_mass=0.1"])).0, Kind::Refused);
    for v in ["0", "1", "10", "100"] {
        let set = format!("gamma_n={v}");
        assert!(matches!(substep(&[&set]).0, Kind::Stable { .. }), "{set}");
    }
}

#[test]
fn a_bolus_starting_across_the_periodic_boundary_runs_like_any_other() {
    let reference = run(&scene(&[])).0;
    for z0 in ["0", "7.8", "7.95", "0.05", "7.999"] {
        assert_eq!(run(&scene(&[&format!("bolus_z0={z0}")])).0, reference, "bolus_z0={z0}");
    }
}

/// The estimate is conservative where it limits: the observed fewest
/// stable substeps never exceed what the check asks for.
#[test]
fn the_step_check_is_conservative() {
    for set in ["k_s=1e5", "k_n=1e5", "bolus_mass=0.1", "bolus_mass=1"] {
        let s = scene(&[set, "unsafe_step=allow"]);
        let needed = StepEstimate::of(&s).substeps_needed(s.dt) as u32;
        assert!(needed > 1, "{set}");
        let stable = |n: u32| run(&Scene { substeps: n, ..s.clone() }).0 == Kind::Stable { substeps: n };
        assert!(stable(needed), "{set}: unstable at the {needed} substeps the check asks for");
        let critical = StepEstimate::of(&s).critical_step;
        let first_stable = (1..=needed).find(|&n| stable(n)).unwrap();
        eprintln!("{set}: estimated critical step {critical:.4e}, needed {needed}, observed fewest stable {first_stable}");
        if first_stable > 1 {
            // The largest step seen to fail is at or above the estimated limit (within 1.5x).
            assert!(s.dt / f64::from(first_stable - 1) >= critical / 1.5, "{set}");
        }
    }
}

#[test]
fn scene_prints_and_reads_the_new_keys() {
    let s = Scene::default();
    let text = s.to_toml();
    assert!(text.contains("integrator = \"verlet\"") && text.contains("unsafe_step = \"refuse\""), "{text}");
    let t =
        s.with_override("integrator=tether_exact").unwrap().with_override("unsafe_step=\"substep\"").unwrap();
    assert_eq!(Scene::from_toml_str(&t.to_toml()).unwrap(), t);
    let e = s.with_override("integrator=rk4").unwrap_err().to_string();
    assert!(e.contains("`integrator`") && e.contains("verlet") && e.contains("tether_exact"), "{e}");
    let e = s.with_override("unsafe_step=maybe").unwrap_err().to_string();
    assert!(e.contains("`unsafe_step`") && e.contains("refuse"), "{e}");
    let e = s.with_override("integrator=3").unwrap_err().to_string();
    assert!(e.contains("`integrator`"), "{e}");
    // The substepped plant says what it chose.
    let plant =
        Oesophagus::new(&s.with_override("k_s=1e5").unwrap().with_override("unsafe_step=substep").unwrap())
            .unwrap();
    let check = plant.step_check();
    assert_eq!((check.requested_substeps, check.substeps, check.safe), (1, 6, true));
    assert!(check.to_string().contains("raised from 1"), "{check}");
}

/// Issue 25 item 8: a heavily damped bolus several tube radii long (diameter 37.8 in a tube of
/// radius 1) touches rings mostly off its own ring plane, so its contacts hold it hardest along
/// the axis. Counted across the axis only, the check asked for 11 substeps, with which the run
/// stops (the bolus too fast) within a few steps; it runs from 13 on. The axial sum asks for more.
#[test]
fn a_long_bolus_is_checked_against_its_contacts_along_the_axis() {
    let s = scene(&[
        "length=6.1292037600803916e1",
        "bolus_diameter=3.782183304688455e1",
        "bolus_z0=1.7088383462232088e1",
        "k_s=6.276561007311911e1",
        "bolus_mass=1.1530504367088863e1",
        "k_n=3.4707487364671266e1",
        "gamma_n=2.4977759976099847e1",
        "sensor_threshold=7.491607930745457e-3",
        "particles_per_ring=47",
        "sensing=threshold",
        "unsafe_step=allow",
    ]);
    let needed = StepEstimate::of(&s).substeps_needed(s.dt) as u32;
    assert!(needed >= 13, "the check asks for {needed} substeps");
    assert_eq!(run(&Scene { substeps: needed, ..s.clone() }).0, Kind::Stable { substeps: needed });
    assert_eq!(run(&Scene { substeps: 11, ..s }).0, Kind::Stopped);
}
