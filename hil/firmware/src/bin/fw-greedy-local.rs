//! Inference-only local firmware: a node in every ring, each running the
//! greedy muscle of every row of the exported node table, computed at
//! compile time (no Q-values in flash, no learning code). Runs on any tube
//! of 5 up to [`capacity::RINGS`] rings (`PERISTALSIS_RINGS` at build time).
#![no_std]
#![no_main]

use controller::frame::{node_fingerprint, Build, ErrorCode};
use controller::{
    greedy_muscles, ActuatorWord, DefaultFixed, Epsilon, Exploration, Muscle, NodePolicy, NodeSpace, Params,
    SensorWord, StateSpace, Step, Topology,
};
use core::sync::atomic::{compiler_fence, Ordering};
use cortex_m_rt::entry;
use peristalsis_firmware::{capacity, measured, self_test_nodes, serve, stack_bytes, Brain};

/// The node table exported by `peristalsis train --config local` (`q_table.rs`, chosen by build.rs).
#[allow(dead_code)]
mod table {
    include!(concat!(env!("OUT_DIR"), "/q_nodes.rs"));
}

const NODES: NodeSpace = match table::nodes() {
    Some(nodes) => nodes,
    None => panic!("q_table.rs: not a valid node space"),
};
/// The greedy muscle of every node row, computed at compile time: the Q-values stay out of flash.
const MUSCLES: [Muscle; table::STATES] = greedy_muscles(&table::Q_BITS);

type Policy = NodePolicy<{ table::STATES }, { capacity::RINGS }>;

/// The controller step, kept out of line so its registers are its own.
#[inline(never)]
fn step<'p>(policy: &'p mut Policy, sensor: &SensorWord) -> &'p ActuatorWord {
    policy.step(sensor)
}

/// The measured window around [`step`], out of line too (see fw-greedy).
#[inline(never)]
fn measured_step<'p>(policy: &'p mut Policy, sensor: &SensorWord) -> &'p ActuatorWord {
    let word = measured(|| step(policy, sensor));
    compiler_fence(Ordering::SeqCst);
    word
}

struct Greedy {
    policy: Policy,
    /// The last step (its word is read where it lies).
    step: Step,
}

impl Brain for Greedy {
    const BUILD: Build = Build::Greedy;
    const CAPACITY: u16 = table::STATES as u16;

    /// Any tube whose node rows are the table's: the same dwell edges and sides, any ring count.
    fn setup(&mut self, space: StateSpace, topology: Topology, _seed: u64) -> Result<u16, ErrorCode> {
        let rows_match = NODES.on(space.rings()).is_some_and(|n| NodeSpace::new(space) == Some(n));
        if topology != Topology::Local || !rows_match {
            defmt::warn!(
                "setup: {} {} is not the compiled node table's rows {}",
                topology,
                space,
                NODES.central()
            );
            return Err(ErrorCode::DoesNotFit);
        }
        if !self.policy.retube(space.rings()) {
            defmt::warn!("setup: {} rings, this build holds {}", space.rings(), capacity::RINGS);
            return Err(ErrorCode::DoesNotFit);
        }
        Ok(node_fingerprint(NODES.central(), MUSCLES.iter().copied()))
    }

    fn start(
        &mut self,
        _epsilon: Epsilon,
        _params: Params<DefaultFixed>,
        _exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        self.policy.reset();
        Ok(())
    }

    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode> {
        self.step = Step::nodes(*measured_step(&mut self.policy, sensor), false);
        Ok(&self.step)
    }

    fn learn(&mut self, _sensor: &SensorWord, _reward: DefaultFixed) -> Result<&Step, ErrorCode> {
        Err(ErrorCode::Unexpected)
    }

    fn end(&mut self, _sensor: SensorWord, _reward: DefaultFixed) -> Result<(), ErrorCode> {
        self.policy.reset();
        Ok(())
    }

    fn stack_bytes(&self) -> u32 {
        stack_bytes()
    }
}

#[entry]
fn main() -> ! {
    let Some(policy) = Policy::from_actions(NODES, MUSCLES) else {
        panic!("q_table.rs: the table's tube is longer than PERISTALSIS_RINGS")
    };
    let mut greedy = Greedy { policy, step: Step::nodes(ActuatorWord::RELAXED, false) };
    // The self-test (no host link) checks every step against the compiled muscles.
    serve(&mut greedy, |brain| {
        self_test_nodes(brain, NODES, |row| MUSCLES.get(row).copied().unwrap_or_default())
    })
}
