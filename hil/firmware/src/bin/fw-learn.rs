//! Learning firmware: the fixed-point (I8F24) Q-learner with its Pcg32
//! exploration RNG, seeded and configured by frames from the host.
#![no_std]
#![no_main]

use controller::frame::{Build, ErrorCode};
use controller::rand_core::SeedableRng;
use controller::{Controller, Epsilon, Exploration, Params, QTable, SensorWord, StateSpace, Step, I8F24};
use cortex_m_rt::entry;
use peristalsis_firmware::{measured, serve, Brain};
use rand_pcg::Pcg32;

/// Table rows this build holds: every named configuration on 20 rings
/// (`dwell` has 61); 24 on the 16K-RAM Cortex-M0 (paper: 21, shared: 4).
#[cfg(not(small_ram))]
const ROWS: usize = 64;
#[cfg(small_ram)]
const ROWS: usize = 24;

/// A zero table over `space` in `slot`, written in place (a temporary
/// table would cost its size again in stack). False if it does not fit.
#[inline(never)]
fn fresh(slot: &mut Option<Controller<I8F24, ROWS>>, space: StateSpace) -> bool {
    *slot = Controller::new(space, QTable::new());
    slot.is_some()
}

struct Learner {
    controller: Option<Controller<I8F24, ROWS>>,
    rng: Pcg32,
    params: Params<I8F24>,
    epsilon: Epsilon,
    exploration: Exploration,
}

impl Brain for Learner {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = ROWS as u16;

    fn setup(&mut self, space: StateSpace, seed: u64) -> Result<u16, ErrorCode> {
        if !fresh(&mut self.controller, space) {
            return Err(ErrorCode::DoesNotFit);
        }
        self.rng = Pcg32::seed_from_u64(seed);
        Ok(0)
    }

    fn start(&mut self, epsilon: u32, alpha: i32, gamma: i32, hold: u16) -> Result<(), ErrorCode> {
        let controller = self.controller.as_mut().ok_or(ErrorCode::Unexpected)?;
        controller.reset();
        // Units of 2^-16 back into an Epsilon (exact for 0 ..= 65536).
        self.epsilon = Epsilon::from_ratio(epsilon, 1 << 16);
        self.exploration = controller::frame::exploration(hold);
        self.params = Params { alpha: I8F24::from_bits(alpha), gamma: I8F24::from_bits(gamma) };
        Ok(())
    }

    fn sense(&mut self, sensor: SensorWord) -> Result<Step, ErrorCode> {
        let controller = self.controller.as_mut().ok_or(ErrorCode::Unexpected)?;
        Ok(measured(|| controller.greedy_step(sensor)))
    }

    fn learn(&mut self, sensor: SensorWord, reward: i32) -> Result<Step, ErrorCode> {
        let controller = self.controller.as_mut().ok_or(ErrorCode::Unexpected)?;
        let reward = I8F24::from_bits(reward);
        let (params, epsilon, exploration, rng) =
            (&self.params, self.epsilon, self.exploration, &mut self.rng);
        Ok(measured(|| controller.learn_step_with(sensor, reward, params, epsilon, exploration, rng)))
    }

    fn end(&mut self, sensor: SensorWord, reward: i32) -> Result<(), ErrorCode> {
        let controller = self.controller.as_mut().ok_or(ErrorCode::Unexpected)?;
        controller.end_episode(sensor, I8F24::from_bits(reward), &self.params);
        Ok(())
    }
}

#[entry]
fn main() -> ! {
    let mut brain = Learner {
        controller: None,
        rng: Pcg32::new(0, 0),
        params: Params { alpha: I8F24::ZERO, gamma: I8F24::ZERO },
        epsilon: Epsilon::ZERO,
        exploration: Exploration::PerStep,
    };
    serve(&mut brain)
}
