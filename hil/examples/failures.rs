//! Which test starts a table fails from on a faulty family (issue 23, item 5): every episode of
//! the test set ("both", or only the silent-neuron draw with `silent`) whose greedy dz stays
//! below the propelled threshold, with the bolus's start ring, the silent ring and the weak
//! ring, for every seed's table, and how often each offset (silent ring - start ring, on the
//! periodic tube) fails.
//!
//! usage: cargo run --release -p hil --example failures -- FAMILY.toml both|silent NAME=DIR...
//! Each DIR holds `seed-*/q_table.json`. The episodes are the robustness study's (test seed,
//! 64 episodes, drawn with the sensor each table's state reads); nothing is chosen on them.
//! `--validation` first: the validation seed's episodes instead, for screening.
//!
//! usage: ... failures -- trace TABLE.json Z0 SILENT_RING: one greedy episode of the table from
//! `bolus_z0 = Z0` with that ring's neuron silent (the table's own scene otherwise), step by
//! step in runs: the firing ring, the row, the window, the contracting rings, the bolus's z.

use anyhow::{Context, Result};
use hil::learn::{eval, Greedy, Tables};
use hil::table::TableFile;
use plant::{Family, Neuron};
use std::collections::BTreeMap;
use std::path::Path;

/// The `trace` mode: one episode, its steps in runs of equal (firing, row, window, actuator).
fn trace(args: &[String]) -> Result<()> {
    let usage = "usage: failures trace TABLE.json Z0 SILENT_RING";
    let file = TableFile::read(Path::new(args.first().context(usage)?))?;
    let z0: f64 = args.get(1).context(usage)?.parse()?;
    let silent: u32 = args.get(2).context(usage)?.parse()?;
    let provenance = file.provenance.as_ref().context("a table with its provenance")?;
    let fault = plant::Fault { ring: silent, neuron: Some(Neuron::Silent), muscle: None, k_s: None };
    let scene = plant::Scene { bolus_z0: z0, faults: vec![fault], ..provenance.scene.clone() };
    let Tables::Central(central) = file.load_tables(scene.rings)? else { anyhow::bail!("a central table") };
    let names = hil::table::state_names(central.space);
    let mut plant = plant::Oesophagus::new(&scene)?;
    let mut greedy = Greedy::new(central.space, &central.fixed).context("the table's space")?;
    let mut runs: Vec<(String, usize, f64, f64)> = Vec::new();
    hil::sil::run_episode(&mut plant, &mut greedy, |moment| {
        let Some(step) = moment.step else { return };
        let firing: Vec<u32> = moment.plant.sense().rings().collect();
        let row = names.get(step.state).map_or("?", String::as_str);
        let contracting: Vec<u32> = step.actuator.rings().collect();
        let key = format!(
            "row {row:<17} window {} contracting {contracting:?} (next firing {firing:?})",
            step.window
        );
        let z = plant::Plant::bolus_z(moment.plant);
        match runs.last_mut() {
            Some(last) if last.0 == key => (last.1, last.3) = (last.1 + 1, z),
            _ => runs.push((key, 1, z, z)),
        }
    })?;
    for (key, steps, from, to) in runs.iter().take(60) {
        println!("{steps:4} steps  {key}  z {from:.3} -> {to:.3}");
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("trace") {
        return trace(&args[1..]);
    }
    let usage = "usage: failures [--validation] FAMILY.toml both|silent NAME=DIR...";
    let (seed, args) = match args.split_first() {
        Some((flag, rest)) if flag == "--validation" => (eval::VALIDATION_SEED, rest),
        _ => (eval::TEST_SEED, &args[..]),
    };
    let family = Family::from_file(Path::new(args.first().context(usage)?))?;
    let family = match args.get(1).map(String::as_str) {
        Some("both") => family,
        Some("silent") => {
            let draws = family.fault_draws().iter().filter(|d| d.neuron.is_some()).cloned().collect();
            family.clone().with_faults(draws)?
        }
        _ => anyhow::bail!(usage),
    };
    for named in args.get(2..).unwrap_or_default() {
        let (name, dir) = named.split_once('=').context(usage)?;
        let mut by_offset: BTreeMap<i64, (usize, usize)> = BTreeMap::new();
        let mut failed_starts: BTreeMap<usize, Vec<u64>> = BTreeMap::new();
        let seeds: Vec<_> = hil::learn::files::seed_tables(std::path::Path::new(dir))?
            .into_iter()
            .map(|(_, path)| path)
            .collect();
        let mut starts = Vec::new();
        for path in &seeds {
            let file = TableFile::read(path)?;
            let tables = file.load_tables(family.base().rings)?;
            let set = file.config.episode_set(&family, seed, 64)?;
            for (i, (start, human)) in set.starts.iter().zip(&set.human_dz).enumerate() {
                let scene = start.scene();
                let rings = i64::from(scene.rings);
                let start_ring = (scene.bolus_z0 / scene.ring_spacing()).floor() as i64;
                let silent = scene.faults.iter().find(|f| f.neuron == Some(Neuron::Silent)).map(|f| f.ring);
                let weak = scene.faults.iter().find(|f| f.muscle.is_some()).map(|f| f.ring);
                let offset = silent.map(|s| (i64::from(s) - start_ring).rem_euclid(rings));
                let dz = tables.greedy_dz(start)?;
                let failed = dz < eval::PROPELLED_DZ;
                if let Some(offset) = offset {
                    let slot = by_offset.entry(offset).or_default();
                    slot.0 += 1;
                    slot.1 += usize::from(failed);
                }
                if starts.len() <= i {
                    starts.push((scene.bolus_z0, start_ring, silent, weak, *human));
                }
                if failed {
                    failed_starts.entry(i).or_default().push(file.seed);
                    println!(
                        "{name} seed {:2} episode {i:2}: z0 {:.3} (ring {start_ring}, {:+.3} from its centre) silent {silent:?} weak {weak:?} dz {dz:.3} human {human:.3}",
                        file.seed,
                        scene.bolus_z0,
                        scene.bolus_z0 - scene.ring_z(start_ring as u32),
                    );
                }
            }
        }
        println!("{name}: failing starts (episode: z0, start ring, silent, weak, human dz; seeds failing)");
        for (i, seeds) in &failed_starts {
            let (z0, ring, silent, weak, human) = starts[*i];
            println!("  {i:2}: z0 {z0:.3} ring {ring} silent {silent:?} weak {weak:?} human {human:.2}; seeds {seeds:?}");
        }
        let offsets: Vec<String> = by_offset
            .iter()
            .filter(|(_, (_, failed))| *failed > 0)
            .map(|(offset, (n, failed))| format!("{offset:+}: {failed}/{n}"))
            .collect();
        println!("{name}: failed / episodes by silent ring - start ring (mod rings): {}", offsets.join(", "));
    }
    Ok(())
}
