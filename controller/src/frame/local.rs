//! The local learning build's [`Brain`]: one [`NodeLearner`] (a node in
//! every ring on one fixed-point table) with its exploration RNG, renewed in
//! place by each `Setup`, from a zero table or a trained one. What
//! `fw-learn-local` and `peristalsis controller --stdio` serve for a
//! `Setup` that names the local topology.

use super::codes::{Build, ErrorCode};
use super::fingerprint::node_fingerprint;
use super::learner::Meter;
use super::server::Brain;
use crate::bus::SensorWord;
use crate::controller::Step;
use crate::local::{Muscle, NodeLearner, NodeSpace, Topology};
use crate::schedule::Schedule;
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::table::QTable;
use crate::value::DefaultFixed;
use core::marker::PhantomData;
use rand_core::{RngCore, SeedableRng};

/// A trained node table every `Setup` starts from, on any tube: `Setup`
/// must name its rows (its space on the scene's ring count).
#[derive(Clone, Copy, Debug)]
pub struct TrainedNodes<'t, const S: usize> {
    space: NodeSpace,
    table: &'t QTable<DefaultFixed, S, { Muscle::COUNT }>,
    fingerprint: u16,
}

impl<'t, const S: usize> TrainedNodes<'t, S> {
    /// `table` over `space` (the tube it was trained on).
    pub fn new(space: NodeSpace, table: &'t QTable<DefaultFixed, S, { Muscle::COUNT }>) -> Self {
        let muscles = (0..space.count()).map(|row| table.greedy_muscle(row).unwrap_or_default());
        TrainedNodes { space, table, fingerprint: node_fingerprint(space.central(), muscles) }
    }
}

/// The fixed-point node learner with `S` rows for tubes of up to `R` rings,
/// RNG `G` (seeded by each `Setup`), measured by `M`.
pub struct LocalLearner<'t, G, M, const S: usize, const R: usize> {
    learner: NodeLearner<DefaultFixed, S, R>,
    rng: G,
    /// The episode's settings (`Start`).
    params: Params<DefaultFixed>,
    epsilon: Epsilon,
    /// A `Setup` fitted.
    ready: bool,
    /// Where each `Setup` starts; `None`: a zero table.
    trained: Option<TrainedNodes<'t, S>>,
    /// The last step (its actuator word is read where it lies).
    step: Step,
    meter: PhantomData<M>,
}

impl<'t, G: RngCore + SeedableRng, M: Meter, const S: usize, const R: usize> LocalLearner<'t, G, M, S, R> {
    /// A learner that waits for its `Setup`, holding `idle` (any node space
    /// that fits) until then; `None` if `idle` does not fit `S` rows and `R` rings.
    pub fn new(idle: NodeSpace, trained: Option<TrainedNodes<'t, S>>) -> Option<Self> {
        Some(LocalLearner {
            learner: NodeLearner::new(idle, QTable::new(), Exploration::PerStep)?,
            rng: G::seed_from_u64(0),
            params: Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO },
            epsilon: Epsilon::ZERO,
            ready: false,
            trained,
            step: Step::nodes(crate::bus::ActuatorWord::RELAXED, false),
            meter: PhantomData,
        })
    }

    fn learner(&mut self) -> Result<&mut NodeLearner<DefaultFixed, S, R>, ErrorCode> {
        if self.ready {
            Ok(&mut self.learner)
        } else {
            Err(ErrorCode::Unexpected)
        }
    }

    /// The node learner (its table).
    pub fn learning(&self) -> &NodeLearner<DefaultFixed, S, R> {
        &self.learner
    }
}

impl<G: RngCore + SeedableRng, M: Meter, const S: usize, const R: usize> Brain
    for LocalLearner<'_, G, M, S, R>
{
    const BUILD: Build = Build::Learn;
    // Node tables hold at most MAX_NODE_ROWS = 497 rows.
    const CAPACITY: u16 = S as u16;

    fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<u16, ErrorCode> {
        self.ready = false;
        let nodes =
            NodeSpace::new(space).filter(|_| topology == Topology::Local).ok_or(ErrorCode::DoesNotFit)?;
        let (table, fingerprint) = match &self.trained {
            Some(t) if t.space.on(space.rings()) != Some(nodes) => return Err(ErrorCode::DoesNotFit),
            Some(t) => (*t.table, t.fingerprint),
            None => (QTable::new(), 0),
        };
        if !self.learner.renew(nodes, &table, Exploration::PerStep) {
            return Err(ErrorCode::DoesNotFit);
        }
        self.rng = G::seed_from_u64(seed);
        self.ready = true;
        Ok(fingerprint)
    }

    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        let learner = self.learner()?;
        // A rule that holds random windows is a central one.
        if !learner.set_exploration(exploration) {
            return Err(ErrorCode::Payload);
        }
        learner.reset();
        (self.epsilon, self.params) = (epsilon, params);
        Ok(())
    }

    /// A self-scheduled episode: epsilon and alpha computed here, measured.
    fn begin(&mut self, schedule: &Schedule, episode: u32) -> Result<(), ErrorCode> {
        let (epsilon, params) = M::measure(|| (schedule.epsilon(episode), schedule.params(episode)));
        self.start(epsilon, params, schedule.exploration())
    }

    fn load(&mut self, row: u16, action: u8, value: DefaultFixed, visits: u16) -> Result<(), ErrorCode> {
        let loaded = self.learner()?.load(usize::from(row), usize::from(action), value, visits);
        loaded.ok_or(ErrorCode::DoesNotFit)
    }

    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode> {
        let learner = self.learner()?;
        let actuator = M::measure(|| *learner.greedy_step(sensor));
        self.step = Step::nodes(actuator, false);
        Ok(&self.step)
    }

    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&Step, ErrorCode> {
        let (epsilon, params) = (self.epsilon, self.params);
        if !self.ready {
            return Err(ErrorCode::Unexpected);
        }
        let (learner, rng) = (&mut self.learner, &mut self.rng);
        let actuator = M::measure(|| *learner.learn_step(sensor, reward, &params, epsilon, rng));
        self.step = Step::nodes(actuator, self.learner.explored());
        Ok(&self.step)
    }

    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        let params = self.params;
        self.learner()?.end_episode(&sensor, reward, &params);
        Ok(())
    }

    fn stack_bytes(&self) -> u32 {
        M::stack_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use crate::bus::SensorWord;
    use crate::settings::{Epsilon, Exploration, Params};
    use crate::state::StateSpace;
    use crate::value::DefaultFixed;
    /// `Setup`'s last byte is the topology (the byte it reserved before, so an older host's 0 is
    /// central); any other value is a corrupt payload.
    #[test]
    fn setup_carries_the_topology_in_its_last_byte() {
        let space = StateSpace::shared_side(20, &[32]).unwrap();
        let setup_len = Kind::Setup.payload_len();
        assert_eq!(setup_len, 2 + 1 + 1 + 2 * 7 + 8 + 1, "space, seed, topology");
        let mut payload = [0u8; 64];
        let mut w = field::Writer::new(&mut payload);
        Message::Setup { space, seed: 9, topology: crate::Topology::Central }.put_payload(&mut w);
        let mut bytes = payload[..setup_len].to_vec();
        for (byte, want) in [
            (0u8, Ok(crate::Topology::Central)),
            (1, Ok(crate::Topology::Local)),
            (2, Err(FrameError::Payload)),
        ] {
            *bytes.last_mut().unwrap() = byte;
            let got = Message::take_payload(Kind::Setup, &mut field::Reader::new(&bytes)).map(|m| match m {
                Message::Setup { topology, .. } => topology,
                other => panic!("{other:?}"),
            });
            assert_eq!(got, want, "topology byte {byte}");
        }
    }

    /// Each learning brain serves only its own topology: the other is `DoesNotFit`, nothing set up.
    #[test]
    fn a_learner_refuses_the_other_topology() {
        use crate::local::NodeSpace;
        use crate::test_rng::Lcg;
        let space = StateSpace::shared_side(20, &[32]).unwrap();
        let mut central = Learner::<Lcg, (), 8>::new(StateSpace::paper(1).unwrap(), None).unwrap();
        let mut local = LocalLearner::<Lcg, (), 125, 32>::new(NodeSpace::new(space).unwrap(), None).unwrap();
        assert_eq!(central.setup(space, crate::Topology::Local, 1), Err(ErrorCode::DoesNotFit));
        assert_eq!(local.setup(space, crate::Topology::Central, 1), Err(ErrorCode::DoesNotFit));
        assert_eq!(local.sense(&SensorWord::NONE).map(|s| s.state), Err(ErrorCode::Unexpected));
        assert_eq!(central.setup(space, crate::Topology::Central, 1), Ok(0));
        assert_eq!(local.setup(space, crate::Topology::Local, 1), Ok(0));
        // A tube past the build's 32 rings, and a rule that holds windows, are refused too.
        assert_eq!(local.setup(space.on(40).unwrap(), crate::Topology::Local, 1), Err(ErrorCode::DoesNotFit));
        assert_eq!(local.setup(space, crate::Topology::Local, 1), Ok(0));
        let params = Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO };
        assert_eq!(local.start(Epsilon::ZERO, params, Exploration::HoldFor(3)), Err(ErrorCode::Payload));
        assert_eq!(local.sense(&SensorWord::firing(3).unwrap()).map(|s| s.state), Ok(crate::Step::NODES));
    }

    /// `Load` sets one entry and its update count in either learner, through the server: after
    /// `Setup` only, inside the space only, and the next `Setup` starts over.
    #[test]
    fn load_sets_one_entry_after_setup_and_inside_the_space() {
        use super::super::server::Server;
        use crate::local::NodeSpace;
        use crate::test_rng::Lcg;
        let space = StateSpace::shared_side(20, &[32]).unwrap();
        let value = DefaultFixed::from_num(0.375);
        let mut central = Learner::<Lcg, (), 8>::new(StateSpace::paper(1).unwrap(), None).unwrap();
        assert_eq!(central.load(0, 3, value, 7), Err(ErrorCode::Unexpected), "before Setup");
        assert_eq!(central.setup(space, crate::Topology::Central, 1), Ok(0));
        assert_eq!(central.load(4, 3, value, 7), Ok(()));
        assert_eq!(central.load(5, 0, value, 7), Err(ErrorCode::DoesNotFit), "row 5 of 5");
        assert_eq!(central.load(0, 32, value, 7), Err(ErrorCode::DoesNotFit), "window 32 of 32");
        let controller = central.learning().controller();
        assert_eq!((controller.table().row(4).unwrap()[3], controller.visits()[4][3]), (value, 7));
        assert_eq!(controller.table().greedy(4).map(|w| w.index()), Some(3), "the greedy cache follows");
        assert_eq!(central.setup(space, crate::Topology::Central, 1), Ok(0));
        let controller = central.learning().controller();
        assert_eq!(
            (controller.table().row(4).unwrap()[3], controller.visits()[4][3]),
            (DefaultFixed::ZERO, 0)
        );

        let nodes = NodeSpace::new(space).unwrap();
        let mut local = LocalLearner::<Lcg, (), 125, 32>::new(nodes, None).unwrap();
        assert_eq!(local.setup(space, crate::Topology::Local, 1), Ok(0));
        assert_eq!(local.load(124, 1, value, 9), Ok(()));
        assert_eq!(local.load(125, 1, value, 9), Err(ErrorCode::DoesNotFit), "row 125 of 125");
        assert_eq!(local.load(0, 2, value, 9), Err(ErrorCode::DoesNotFit), "two actions");

        // Through the server: acknowledged, and in sequence.
        let mut server = Server::new(central);
        let frame = |seq, msg| {
            let mut out = [0u8; super::super::MAX_FRAME];
            let n = Frame::new(seq, msg).encode(&mut out);
            out[..n].to_vec()
        };
        let load = Message::Load { row: 2, action: 1, value, visits: 3 };
        let reply = |s: &mut Server<_>, seq, msg| s.receive(&frame(seq, msg)).1.map(|f| f.msg);
        assert_eq!(
            reply(&mut server, 0, load),
            Some(Message::Error { code: ErrorCode::Unexpected, expected: 0 }),
            "before Setup"
        );
        let setup = Message::Setup { space, seed: 1, topology: crate::Topology::Central };
        assert!(matches!(reply(&mut server, 0, setup), Some(Message::Ready { .. })));
        assert_eq!(reply(&mut server, 1, load), Some(Message::Ack));
        let far = Message::Load { row: 9, action: 1, value, visits: 3 };
        assert_eq!(
            reply(&mut server, 2, far),
            Some(Message::Error { code: ErrorCode::DoesNotFit, expected: 3 })
        );
        assert_eq!(server.brain().learning().controller().visits()[2][1], 3);
    }
}
