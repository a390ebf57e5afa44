//! No allocation after the first episode of a training run (issue 26): a counting global
//! allocator (this test binary's own) counts the allocations of this thread while armed, and
//! `train`'s progress call after every episode reads the count. An episode that ends without a
//! checkpoint (the lockstep and validation scores every `episodes / CHECKPOINTS` episodes, which
//! do allocate: their tables, their rows; so do the greedy evaluations of a configuration that
//! keeps the best of them) must allocate nothing, from the second episode on.

use hil::learn::{train, Config, Protocol, CHECKPOINTS};
use plant::{Family, Scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

/// [`System`], counting this thread's allocations (and reallocations) while armed.
struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: a thread being torn down has no locals left, and is not measured.
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: every call goes to `System` unchanged; counting touches only const thread-locals,
// which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Episodes of each run: two per checkpoint, so every odd-numbered episode ends without one.
const EPISODES: u32 = 2 * CHECKPOINTS;

/// The allocations of each episode of a short training run of `config` on `family` (index
/// k: the episode whose progress call says k + 1 done), with the checkpoints' in the episodes
/// they end.
fn allocations_per_episode(family: &Family, mut config: Config) -> Vec<u64> {
    config.episodes = EPISODES;
    // The rollout pass runs after the last episode's count, outside what is measured here.
    config.rollouts = 0;
    let evaluation = config.evaluation(family, Protocol { test: 1, validation: 1 }).unwrap();
    // Room for every count up front: pushing within capacity does not allocate.
    let mut counts = Vec::with_capacity(EPISODES as usize + 1);
    COUNT.set(0);
    counts.push(0);
    ARMED.set(true);
    let run = train(family, &evaluation, &config, 1, |_| counts.push(COUNT.get()));
    ARMED.set(false);
    run.unwrap();
    assert_eq!(counts.len(), EPISODES as usize + 1);
    counts.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Every episode after the first that ends without a checkpoint allocates nothing.
fn assert_no_allocation(what: &str, family: &Family, config: Config) {
    // A configuration that keeps the best of greedy evaluations (`evaluations`) scores its table
    // on the validation set every `episodes / evaluations` episodes, which allocates as a
    // checkpoint does.
    let evaluated = |done: usize| {
        EPISODES.checked_div(config.evaluations).is_some_and(|e| done.is_multiple_of(e.max(1) as usize))
    };
    let per_episode = allocations_per_episode(family, config.clone());
    let every = (EPISODES / CHECKPOINTS) as usize;
    let allocating: Vec<(usize, u64)> = per_episode
        .iter()
        .enumerate()
        .skip(1)
        .filter(|&(k, &n)| (k + 1) % every != 0 && !evaluated(k + 1) && n > 0)
        .map(|(k, &n)| (k + 1, n))
        .collect();
    assert!(
        allocating.is_empty(),
        "{what}: episodes (1-based) that allocated, with their counts: {allocating:?} (all: {per_episode:?})"
    );
}

/// `base` with starts drawn over the tube (what `peristalsis train` trains on without
/// `--fixed-start`).
fn random_starts_of(base: Scene) -> Family {
    let length = base.length;
    Family::new(base, &[("bolus_z0", 0.0, length)]).unwrap()
}

/// The default scene with random starts: `peristalsis train`'s default.
fn random_starts() -> Family {
    random_starts_of(Scene::default())
}

fn scene_file(name: &str) -> Family {
    Family::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes").join(name)).unwrap()
}

#[test]
fn default_training_allocates_only_in_its_first_episode() {
    assert_no_allocation("default, random starts", &random_starts(), Config::default_config());
}

#[test]
fn fixed_start_training_allocates_only_in_its_first_episode() {
    assert_no_allocation("default, fixed start", &Family::fixed(Scene::default()), Config::default_config());
}

#[test]
fn faulty_family_training_allocates_only_in_its_first_episode() {
    assert_no_allocation("faulty.toml", &scene_file("faulty.toml"), Config::default_config());
}

#[test]
fn local_training_allocates_only_in_its_first_episode() {
    let local = Config::named("local").unwrap();
    assert_no_allocation("local, random starts", &random_starts(), local.clone());
    assert_no_allocation("local, faulty.toml", &scene_file("faulty.toml"), local);
}

/// A ring of another tether stiffness drawn per episode (`k_s` faults: the per-ring stiffness
/// and, under `tether_exact`, the per-ring flows), on both integrators.
#[test]
fn stiff_ring_training_allocates_only_in_its_first_episode() {
    for integrator in ["verlet", "tether_exact"] {
        let base = Scene::default().with_override(&format!("integrator = \"{integrator}\"")).unwrap();
        let stiff = plant::FaultDraw { ring: [0, 19], neuron: None, muscle: None, k_s: Some(1.5) };
        let family = random_starts_of(base).with_faults(vec![stiff]).unwrap();
        assert_no_allocation(&format!("a stiff ring, {integrator}"), &family, Config::default_config());
    }
}

/// Several boluses (`[[bolus]]` tables: a scene with vectors), from their own start and from
/// starts drawn over the tube (each bolus in its cell).
#[test]
fn two_boluses_training_allocates_only_in_its_first_episode() {
    let fixed = scene_file("two-boluses.toml");
    assert_no_allocation("two-boluses.toml", &fixed, Config::default_config());
    let drawn = random_starts_of(fixed.base().clone());
    assert_no_allocation("two-boluses.toml, random starts", &drawn, Config::default_config());
}

/// The counter does count: the measure can fail.
#[test]
fn the_counter_counts() {
    COUNT.set(0);
    ARMED.set(true);
    let v = std::hint::black_box(vec![1u8; 3]);
    ARMED.set(false);
    drop(v);
    assert_eq!(COUNT.get(), 1);
}
