//! How far the plant and LAMMPS agree on one episode: the one comparison the
//! cross-check tests and `peristalsis lammps --run` both make.

use super::Actuation;
use crate::oesophagus::{BlowUp, Oesophagus};
use std::time::Instant;

/// One native episode under a deck's actuation: every bolus's z at the
/// start and after every control step, as a LAMMPS run reports them.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantRun {
    /// The (first) bolus's z.
    pub trajectory: Vec<f64>,
    /// Every bolus's centre z (the mean of its beads'), bolus by bolus.
    pub boluses: Vec<Vec<f64>>,
    /// Wall time of the stepping alone (not the start-up relaxation).
    pub seconds: f64,
}

impl PlantRun {
    /// Runs the plant for its scene's steps under `actuation`, from `start`
    /// (a window acts on the sensor word as `driver.py` does).
    pub fn of(start: &Oesophagus, actuation: &Actuation) -> Result<PlantRun, BlowUp> {
        let mut plant = start.clone();
        let rings = plant.scene().rings;
        let steps = plant.scene().steps as usize;
        let mut trajectory = Vec::with_capacity(steps + 1);
        trajectory.push(plant.bolus_position().z);
        let mut boluses: Vec<Vec<f64>> =
            (0..plant.bolus_count()).map(|i| vec![plant.bolus_z_of(i)]).collect();
        let started = Instant::now();
        let mut sensor = plant.sense();
        for _ in 0..steps {
            let word = match actuation {
                Actuation::Fixed(word) => *word,
                Actuation::Window(window) => window.actuate(sensor, rings),
            };
            sensor = plant.step(word)?.sensor;
            trajectory.push(plant.bolus_position().z);
            for (i, z) in boluses.iter_mut().enumerate() {
                z.push(plant.bolus_z_of(i));
            }
        }
        Ok(PlantRun { trajectory, boluses, seconds: started.elapsed().as_secs_f64() })
    }
}

/// How two runs' bolus trajectories agree.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Agreement {
    pub final_dz_plant: f64,
    pub final_dz_lammps: f64,
    /// |final_dz_lammps - final_dz_plant| / |final_dz_plant|.
    pub final_dz_rel: f64,
    /// Largest |z_lammps - z_plant| over the control steps (and boluses).
    pub max_step_abs: f64,
    /// `max_step_abs` over the bolus's largest travel from its start (the
    /// per-step difference relative to how far the bolus went).
    pub max_step_rel: f64,
}

/// Why two trajectories cannot be compared.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum AgreementError {
    #[error("the plant has {plant} boluses, LAMMPS {lammps}")]
    Boluses { plant: usize, lammps: usize },
    #[error(
        "the plant has {plant} values of a bolus's z, LAMMPS {lammps} (one a control step, and the start)"
    )]
    Steps { plant: usize, lammps: usize },
}

impl Agreement {
    /// One bolus's trajectories (start, then one value a control step).
    pub fn of(plant: &[f64], lammps: &[f64]) -> Result<Agreement, AgreementError> {
        let (Some((&p0, _)), Some((&l0, _)), true) =
            (plant.split_first(), lammps.split_first(), plant.len() == lammps.len())
        else {
            return Err(AgreementError::Steps { plant: plant.len(), lammps: lammps.len() });
        };
        let final_dz_plant = plant[plant.len() - 1] - p0;
        let final_dz_lammps = lammps[lammps.len() - 1] - l0;
        let final_dz_rel = (final_dz_lammps - final_dz_plant).abs() / final_dz_plant.abs();
        let max_step_abs = plant.iter().zip(lammps).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let travel = plant.iter().map(|z| (z - p0).abs()).fold(0.0, f64::max);
        Ok(Agreement {
            final_dz_plant,
            final_dz_lammps,
            final_dz_rel,
            max_step_abs,
            max_step_rel: max_step_abs / travel,
        })
    }

    /// [`Agreement::of`] for every bolus: the final dz are the means over
    /// the boluses (as the plant's `final_dz`); the relative measures are the
    /// worst bolus's difference over the largest bolus's distance and travel
    /// (a bolus that barely moves is not divided by its own near-zero distance).
    pub fn of_boluses(plant: &[Vec<f64>], lammps: &[Vec<f64>]) -> Result<Agreement, AgreementError> {
        if plant.len() != lammps.len() || plant.is_empty() {
            return Err(AgreementError::Boluses { plant: plant.len(), lammps: lammps.len() });
        }
        let each: Vec<Agreement> =
            plant.iter().zip(lammps).map(|(p, l)| Agreement::of(p, l)).collect::<Result<_, _>>()?;
        let mean = |f: fn(&Agreement) -> f64| each.iter().map(f).sum::<f64>() / each.len() as f64;
        let worst = |f: fn(&Agreement) -> f64| each.iter().map(f).fold(0.0, f64::max);
        let travel =
            plant.iter().map(|z| z.iter().map(|v| (v - z[0]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        Ok(Agreement {
            final_dz_plant: mean(|a| a.final_dz_plant),
            final_dz_lammps: mean(|a| a.final_dz_lammps),
            final_dz_rel: worst(|a| (a.final_dz_lammps - a.final_dz_plant).abs())
                / worst(|a| a.final_dz_plant.abs()),
            max_step_abs: worst(|a| a.max_step_abs),
            max_step_rel: worst(|a| a.max_step_abs) / travel,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_bolus_over_the_largest_travel() {
        // Bolus 0 travels 2 and ends 0.25 off; bolus 1 stays but is 0.5 off at step 1.
        let plant = vec![vec![0.0, 1.0, 2.0], vec![4.0, 4.0, 4.0]];
        let lammps = vec![vec![0.0, 1.0, 2.25], vec![4.0, 4.5, 4.0]];
        let a = Agreement::of_boluses(&plant, &lammps).unwrap();
        assert_eq!(a.max_step_abs, 0.5);
        assert_eq!(a.max_step_rel, 0.25);
        assert_eq!((a.final_dz_plant, a.final_dz_lammps), (1.0, 1.125));
        assert_eq!(a.final_dz_rel, 0.125);
    }

    #[test]
    fn unequal_runs_are_refused() {
        assert_eq!(Agreement::of(&[0.0, 1.0], &[0.0]), Err(AgreementError::Steps { plant: 2, lammps: 1 }));
        assert_eq!(
            Agreement::of_boluses(&[vec![0.0]], &[]),
            Err(AgreementError::Boluses { plant: 1, lammps: 0 })
        );
    }
}
