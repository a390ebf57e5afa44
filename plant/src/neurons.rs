//! The neuron layer on the plant side: ring displacements to a sensor word.

use controller::SensorWord;

/// The ring with the largest mean outward displacement fires, if that
/// displacement is above `threshold`; otherwise no neuron fires. Ties go to
/// the lowest ring index.
pub fn firing_ring(displacements: impl IntoIterator<Item = f64>, threshold: f64) -> SensorWord {
    let mut best: Option<(usize, f64)> = None;
    for (k, d) in displacements.into_iter().enumerate() {
        if d > threshold && best.is_none_or(|(_, b)| d > b) {
            best = Some((k, d));
        }
    }
    best.and_then(|(k, _)| SensorWord::firing(k as u32)).unwrap_or(SensorWord::NONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_displacement_above_threshold_fires() {
        assert_eq!(firing_ring([0.0, 0.2, 0.3, 0.1], 0.05).ring(), Some(2));
        assert_eq!(firing_ring([0.0, 0.04, 0.01], 0.05), SensorWord::NONE);
        assert_eq!(firing_ring([0.2, 0.2], 0.05).ring(), Some(0));
        assert_eq!(firing_ring([], 0.0), SensorWord::NONE);
    }
}
