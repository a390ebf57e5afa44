//! Inference-only firmware: the greedy window of every row of the exported
//! table, computed at compile time (no Q-values in flash, no learning code).
#![no_std]
#![no_main]

use controller::frame::{fingerprint, Build, ErrorCode};
use controller::{
    greedy_windows, DefaultFixed, Epsilon, Exploration, GreedyPolicy, Params, SensorWord, StateSpace, Step,
    Topology, Window,
};
use core::sync::atomic::{compiler_fence, Ordering};
use cortex_m_rt::entry;
use peristalsis_firmware::{measured, self_test, serve, stack_bytes, Brain};

/// The table exported by `peristalsis train` (`q_table.rs`, chosen by build.rs).
#[allow(dead_code)]
mod table {
    include!(concat!(env!("OUT_DIR"), "/q_table.rs"));
}

const SPACE: StateSpace = match table::space() {
    Some(space) => space,
    None => panic!("q_table.rs: not a valid state space"),
};
/// The greedy window of every row, computed at compile time: the Q-values stay out of flash.
const WINDOWS: [Window; table::STATES] = greedy_windows(&table::Q_BITS);

/// The controller step, kept out of line so its registers are its own
/// (inlined into the frame loop it spills to the stack).
#[inline(never)]
fn step<'p>(policy: &'p mut GreedyPolicy<{ table::STATES }>, sensor: &SensorWord) -> &'p Step {
    policy.step(sensor)
}

/// The measured window around [`step`], out of line too: what the window
/// holds (argument moves, the call) then does not depend on how the frame
/// loop around it happens to allocate registers.
#[inline(never)]
fn measured_step<'p>(policy: &'p mut GreedyPolicy<{ table::STATES }>, sensor: &SensorWord) -> &'p Step {
    let step = measured(|| step(policy, sensor));
    // Keeps the stop marker from becoming a tail call, which would pull
    // this function's epilogue into the window.
    compiler_fence(Ordering::SeqCst);
    step
}

struct Greedy {
    policy: GreedyPolicy<{ table::STATES }>,
}

impl Brain for Greedy {
    const BUILD: Build = Build::Greedy;
    const CAPACITY: u16 = table::STATES as u16;

    fn setup(&mut self, space: StateSpace, topology: Topology, _seed: u64) -> Result<u16, ErrorCode> {
        if topology != Topology::Central {
            defmt::warn!("setup: a local controller asked of the central greedy build");
            return Err(ErrorCode::DoesNotFit);
        }
        if space != SPACE {
            defmt::warn!("setup: the scene's state space {} is not the compiled table's {}", space, SPACE);
            return Err(ErrorCode::DoesNotFit);
        }
        self.policy.reset();
        Ok(fingerprint(&SPACE, self.policy.windows().iter().copied()))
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
        Ok(measured_step(&mut self.policy, sensor))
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
    let Some(policy) = GreedyPolicy::from_windows(SPACE, WINDOWS) else {
        panic!("q_table.rs: more states than rows")
    };
    // The self-test (no host link) checks every step against the compiled windows.
    serve(&mut Greedy { policy }, |brain| self_test(brain, SPACE, |row| WINDOWS.get(row).copied()))
}
