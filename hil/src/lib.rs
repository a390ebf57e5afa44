//! Software-in-the-loop harness: the plant and a controller, coupled only
//! through the bus words. One module a stage: `sil` (the closed loop and what
//! runs in it), `learn` (training, seed studies, verify), `table` (table
//! files: schema, provenance, generated code, parsing it back), `pil` (the
//! firmware in QEMU), `report`, `sweep`, `output`, `viz` (curves, pictures,
//! ParaView and XYZ files), `motility` (an episode's record and its wave metrics),
//! `simulate` (one watched episode and its report), `lammps` (the deck
//! committed, the cross-check with a verdict, LAMMPS opened as a plant).

pub mod fuzz;
pub mod lammps;
pub mod learn;
pub mod motility;
pub mod output;
pub mod pil;
pub mod report;
pub mod serve;
pub mod sil;
pub mod simulate;
pub mod sweep;
pub mod table;
pub mod viz;

pub use sil::policy::FixedPolicy;
pub use sil::{run_episode, BusController, EpisodeSummary, Moment};
