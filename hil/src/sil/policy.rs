//! Fixed (non-learning) policies: the baselines a learned policy is judged by.

use crate::sil::BusController;
use controller::{ActuatorWord, SensorWord, Step, Window};
use plant::BlowUp;
use std::str::FromStr;

/// A policy that never changes its rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixedPolicy {
    /// The same window around whichever ring fires (nothing when none fires).
    Window(Window),
    /// The same absolute rings all episode, whatever the sensors say.
    Rings(ActuatorWord),
}

impl FixedPolicy {
    /// What this policy does on a tube of `rings` rings.
    pub fn on(self, rings: u32) -> FixedController {
        FixedController { policy: self, rings }
    }
}

/// The accepted spellings, for error messages.
pub const POLICY_SYNTAX: &str =
    "none | human | window:BBBBB (a(i-2)..a(i+2), e.g. window:11100) | rings:LIST (absolute rings, e.g. rings:8,9)";

/// A `--policy` spelling that names no fixed policy.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--policy `{text}`: {why}; expected {POLICY_SYNTAX}")]
pub struct PolicyError {
    /// The spelling given.
    pub text: String,
    /// What is wrong with it.
    pub why: PolicyFault,
}

/// What is wrong with a policy spelling.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PolicyFault {
    /// A window that is no five bits.
    #[error(transparent)]
    Window(#[from] controller::WindowParseError),
    /// `rings:` with no ring.
    #[error("name at least one ring (for no contraction use `none`)")]
    NoRing,
    /// A ring that is no whole number (or an empty place in the list).
    #[error("a ring is a whole number, rings separated by single commas (e.g. rings:8,9)")]
    RingSyntax,
    /// A ring past the bus.
    #[error("ring {0} is beyond the bus (0..{max})", max = controller::MAX_RINGS)]
    BeyondBus(u32),
    /// No policy of that name.
    #[error("unknown policy")]
    Unknown,
}

impl FromStr for FixedPolicy {
    type Err = PolicyError;

    fn from_str(text: &str) -> Result<FixedPolicy, PolicyError> {
        let bad = |why: PolicyFault| PolicyError { text: text.into(), why };
        match text {
            "none" => Ok(FixedPolicy::Rings(ActuatorWord::RELAXED)),
            "human" => Ok(FixedPolicy::Window(Window::HUMAN)),
            _ => {
                if let Some(bits) = text.strip_prefix("window:") {
                    Window::parse(bits).map(FixedPolicy::Window).map_err(|e| bad(e.into()))
                } else if let Some(list) = text.strip_prefix("rings:") {
                    if list.trim().is_empty() {
                        return Err(bad(PolicyFault::NoRing));
                    }
                    let mut word = ActuatorWord::RELAXED;
                    for item in list.split(',') {
                        let ring: u32 = item.trim().parse().map_err(|_| bad(PolicyFault::RingSyntax))?;
                        if ring >= controller::MAX_RINGS {
                            return Err(bad(PolicyFault::BeyondBus(ring)));
                        }
                        word = word.with(ring);
                    }
                    Ok(FixedPolicy::Rings(word))
                } else {
                    Err(bad(PolicyFault::Unknown))
                }
            }
        }
    }
}

impl std::fmt::Display for FixedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FixedPolicy::Window(w) if *w == Window::HUMAN => write!(f, "human"),
            FixedPolicy::Window(w) => write!(f, "window:{w}"),
            FixedPolicy::Rings(word) if word.is_relaxed() => write!(f, "none"),
            FixedPolicy::Rings(word) => {
                let rings: Vec<String> = word.rings().map(|k| k.to_string()).collect();
                write!(f, "rings:{}", rings.join(","))
            }
        }
    }
}

/// A fixed policy bound to a tube.
#[derive(Clone, Copy, Debug)]
pub struct FixedController {
    policy: FixedPolicy,
    rings: u32,
}

impl BusController for FixedController {
    type Error = BlowUp;

    /// A fixed policy has no table: its step's `state` is the paper's (the
    /// firing ring, `rings` when none fires), its `window` the rule's own
    /// (the empty window for absolute rings), and it never explores.
    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        let mut step =
            Step { state: 0, window: Window::default(), actuator: ActuatorWord::RELAXED, explored: false };
        self.step_into(sensor, reward, &mut step)?;
        Ok(step)
    }

    /// The step placed where the loop keeps it (the actuator word in place).
    /// Inline: a few instructions on the paper's tube, run every control step.
    #[inline]
    fn step_into(&mut self, sensor: &SensorWord, _reward: f64, step: &mut Step) -> Result<(), BlowUp> {
        step.state = sensor.ring().unwrap_or(self.rings) as usize;
        step.explored = false;
        match &self.policy {
            &FixedPolicy::Window(window) => {
                step.window = window;
                // Relaxed in place: only the words in use are cleared (one store on the paper's tube).
                step.actuator.set_low(0);
                window.actuate_into(sensor, self.rings, &mut step.actuator);
            }
            FixedPolicy::Rings(word) => {
                step.window = Window::default();
                step.actuator = *word;
            }
        }
        Ok(())
    }
}

/// A recorded episode played back: one window per control step, each
/// applied around whichever ring fires at that step (as [`FixedPolicy::Window`]
/// does with one window). This is how the CLI replays the actions of an agent
/// outside the loop, such as a Python one on the Gymnasium environment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WindowReplay {
    windows: Vec<Window>,
}

/// The largest replay file read: 64 MiB, about ten million windows.
pub const MAX_REPLAY_BYTES: u64 = 64 << 20;

/// A replay that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A line that is no window.
    #[error("line {number}: `{content}`")]
    Line {
        /// The line's number, from 1.
        number: u64,
        /// What it holds.
        content: String,
        /// Why it is no window.
        #[source]
        cause: controller::WindowParseError,
    },
    /// The file system refused.
    #[error("{}", path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        cause: plant::capped::CappedReadError,
    },
    /// A bad line of a file.
    #[error("{}", path.display())]
    InFile {
        /// The file.
        path: std::path::PathBuf,
        /// The bad line.
        #[source]
        cause: Box<ReplayError>,
    },
}

impl WindowReplay {
    /// Parses a replay: one window per line in the paper's notation. A bad
    /// line is an error naming its number (from 1).
    pub fn parse(text: &str) -> Result<WindowReplay, ReplayError> {
        let mut windows = Vec::new();
        for (number, line) in (1u64..).zip(text.lines()) {
            let content = line.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let window = Window::parse(content).map_err(|cause| ReplayError::Line {
                number,
                content: content.into(),
                cause,
            })?;
            windows.push(window);
        }
        Ok(WindowReplay { windows })
    }

    /// Reads a replay file (see [`Self::parse`]); errors name the file. Files
    /// over [`MAX_REPLAY_BYTES`] are refused (`/dev/zero` must not read forever).
    pub fn read(path: &std::path::Path) -> Result<WindowReplay, ReplayError> {
        let path_buf = || path.to_path_buf();
        let text = plant::capped::read_to_string(path, MAX_REPLAY_BYTES)
            .map_err(|cause| ReplayError::Read { path: path_buf(), cause })?;
        WindowReplay::parse(&text)
            .map_err(|cause| ReplayError::InFile { path: path_buf(), cause: Box::new(cause) })
    }

    /// Windows in the replay, one per control step.
    pub fn len(&self) -> usize {
        self.windows.len()
    }

    /// Whether the replay holds no window.
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// The replay from its first step, bound to a tube of `rings` rings.
    pub fn on(&self, rings: u32) -> ReplayController {
        ReplayController { windows: self.windows.clone(), next: 0, rings }
    }
}

/// A [`WindowReplay`] being played.
#[derive(Clone, Debug)]
pub struct ReplayController {
    windows: Vec<Window>,
    next: usize,
    rings: u32,
}

impl BusController for ReplayController {
    type Error = BlowUp;

    /// The next recorded window around the firing ring (the state is the
    /// paper's, as for a fixed policy). Past the end of the recording the
    /// tube relaxes: callers check the length against the episode first.
    fn step(&mut self, sensor: &SensorWord, _reward: f64) -> Result<Step, BlowUp> {
        let (window, actuator) = match self.windows.get(self.next) {
            Some(&w) => (w, w.actuate(*sensor, self.rings)),
            None => (Window::default(), ActuatorWord::RELAXED),
        };
        self.next = self.next.saturating_add(1);
        let state = sensor.ring().unwrap_or(self.rings) as usize;
        Ok(Step { state, window, actuator, explored: false })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policies_parse_and_print_back() {
        for text in ["none", "human", "window:11100", "rings:8,9", "rings:8,40,1023"] {
            assert_eq!(text.parse::<FixedPolicy>().unwrap().to_string(), text);
        }
        let bad = |text: &str| text.parse::<FixedPolicy>().unwrap_err().to_string();
        assert!(bad("window:1100").contains("window:BBBBB"));
        assert!("rings:8,x".parse::<FixedPolicy>().is_err());
        assert!(bad("rings:").contains("at least one ring"));
        assert!(bad("rings:1024").contains("beyond the bus (0..1024)"));
        assert!(bad("greedy").contains("unknown policy"));
    }

    #[test]
    fn replays_parse_windows_per_line_and_name_a_bad_line() {
        let replay = WindowReplay::parse("# agent\n11000\n\n[1 1 1 0 0]  # moving\n00000\n").unwrap();
        assert_eq!(replay.len(), 3);
        let mut c = replay.on(20);
        let fire = |ring| SensorWord::firing(ring).unwrap();
        assert_eq!(c.step(&fire(10), 0.0).unwrap().actuator, Window::HUMAN.actuate(fire(10), 20));
        assert_eq!(c.step(&fire(0), 0.0).unwrap().actuator, ActuatorWord::from_bits((0b11 << 18) | 1));
        assert_eq!(c.step(&fire(5), 0.0).unwrap().actuator, ActuatorWord::RELAXED);
        assert_eq!(c.step(&fire(5), 0.0).unwrap().actuator, ActuatorWord::RELAXED);
        let e = WindowReplay::parse("11000\n1100\n").unwrap_err().to_string();
        assert!(e.starts_with("line 2: `1100`"), "{e}");
        assert!(WindowReplay::parse("11000\n11002").unwrap_err().to_string().contains("line 2"));
    }
}
