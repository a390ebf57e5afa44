//! Fixed (non-learning) policies: the baselines a learned policy is judged by.

use crate::harness::BusController;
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

impl FromStr for FixedPolicy {
    type Err = String;

    fn from_str(text: &str) -> Result<FixedPolicy, String> {
        let bad = |why: &str| format!("--policy `{text}`: {why}; expected {POLICY_SYNTAX}");
        match text {
            "none" => Ok(FixedPolicy::Rings(ActuatorWord::RELAXED)),
            "human" => Ok(FixedPolicy::Window(Window::HUMAN)),
            _ => {
                if let Some(bits) = text.strip_prefix("window:") {
                    Window::parse(bits).map(FixedPolicy::Window).map_err(|e| bad(&e.to_string()))
                } else if let Some(list) = text.strip_prefix("rings:") {
                    if list.trim().is_empty() {
                        return Err(bad("name at least one ring (for no contraction use `none`)"));
                    }
                    let mut word = ActuatorWord::RELAXED;
                    for item in list.split(',').filter(|s| !s.trim().is_empty()) {
                        let ring: u32 = item.trim().parse().map_err(|_| bad("a ring is a whole number"))?;
                        if ring >= controller::MAX_RINGS {
                            return Err(bad(&format!(
                                "ring {ring} is beyond the bus (0..{})",
                                controller::MAX_RINGS
                            )));
                        }
                        word = word.with(ring);
                    }
                    Ok(FixedPolicy::Rings(word))
                } else {
                    Err(bad("unknown policy"))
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
                let rings: Vec<String> = (0..controller::MAX_RINGS)
                    .filter(|&k| word.contracts(k))
                    .map(|k| k.to_string())
                    .collect();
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
    fn step(&mut self, sensor: SensorWord, _reward: f64) -> Result<Step, BlowUp> {
        let (window, actuator) = match self.policy {
            FixedPolicy::Window(w) => (w, w.actuate(sensor, self.rings)),
            FixedPolicy::Rings(word) => (Window::default(), word),
        };
        let state = sensor.ring().unwrap_or(self.rings) as usize;
        Ok(Step { state, window, actuator, explored: false })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policies_parse_and_print_back() {
        for text in ["none", "human", "window:11100", "rings:8,9"] {
            assert_eq!(text.parse::<FixedPolicy>().unwrap().to_string(), text);
        }
        assert!("window:1100".parse::<FixedPolicy>().unwrap_err().contains("window:BBBBB"));
        assert!("rings:8,x".parse::<FixedPolicy>().is_err());
        assert!("rings:".parse::<FixedPolicy>().unwrap_err().contains("at least one ring"));
        assert!("rings:40".parse::<FixedPolicy>().unwrap_err().contains("beyond the bus"));
        assert!("greedy".parse::<FixedPolicy>().unwrap_err().contains("unknown policy"));
    }
}
