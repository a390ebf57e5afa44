//! The controller side of a run: what it must hold for a table or a
//! configuration on a tube ([`holds`]), and the controller started and set up
//! for it ([`connect`]): QEMU with a firmware, or a process.

use super::client::{table_fingerprint, Client, WireError};
use super::elf::{self, read_elf};
use super::link::Link;
use super::qemu::{check_qemu, QemuRun};
use super::twin::Twin;
use super::{Mode, Options, PilError, Via, TARGETS};
use crate::learn::{Central, Tables};
use crate::table::TableFile;
use controller::frame::node_fingerprint;
use controller::{NodeSpace, Topology};
use std::time::Duration;

/// The controller side, started.
pub(super) struct Started {
    pub(super) wire: Client,
    pub(super) qemu: Option<QemuRun>,
    pub(super) elf: Option<elf::Elf>,
    pub(super) name: String,
    pub(super) target: Option<String>,
}

pub(super) fn start_controller(via: &Via, timeout: Duration) -> Result<Started, PilError> {
    match via {
        Via::Qemu { qemu, firmware, target, plugin, defmt_log } => {
            check_qemu(qemu)?;
            if !firmware.exists() {
                let build_args = if target == TARGETS[0].0 { String::new() } else { format!(" {target}") };
                return Err(PilError::FirmwareMissing { firmware: firmware.clone(), build_args });
            }
            let e = read_elf(firmware)?;
            let marks = match plugin {
                Some(p) => {
                    if !p.exists() {
                        return Err(PilError::PluginMissing(p.clone()));
                    }
                    let s = e.symbol("insn_mark_start").ok_or(PilError::NoSymbol("insn_mark_start"))?;
                    let t = e.symbol("insn_mark_stop").ok_or(PilError::NoSymbol("insn_mark_stop"))?;
                    Some((p.as_path(), s, t))
                }
                None => None,
            };
            let (link, run) = QemuRun::launch(qemu, firmware, target, marks, defmt_log.as_deref(), timeout)?;
            Ok(Started {
                wire: Client::new(link),
                qemu: Some(run),
                elf: Some(e),
                name: format!("qemu {}", firmware.display()),
                target: Some(target.clone()),
            })
        }
        Via::Process(argv) => Ok(Started {
            wire: Client::new(Link::process(argv, timeout).map_err(WireError::from)?),
            qemu: None,
            elf: None,
            name: argv.join(" "),
            target: None,
        }),
    }
}

/// Starts the controller side and sets it up for `space` (central or local, `topology`): it must be
/// a learning build for a learning run, hold the greedy table whose `fingerprint` is given, and
/// have room for `rows` rows.
pub(super) fn connect(options: &Options, holds: &Holds) -> Result<Started, PilError> {
    let Holds { space, topology, rows, fingerprint, .. } = *holds;
    let mut started = start_controller(&options.via, options.timeout)?;
    let wire = &mut started.wire;
    let ready = wire.setup(space, topology, options.seed).map_err(|e| {
        if e.is_does_not_fit() {
            PilError::SceneDoesNotFit { cause: e, space: format!("{topology:?} {space:?}") }
        } else {
            PilError::Wire(e)
        }
    })?;
    if options.mode == Mode::Learn && !ready.learns {
        return Err(PilError::WrongBuild { what: wire.what().into(), build: ready.build });
    }
    if let Some(want) = fingerprint {
        if ready.fingerprint != want {
            let table = options.table.display();
            let fix = match &options.via {
                Via::Qemu { .. } => {
                    format!("rebuild it with `bash scripts/firmware-build.sh --table {table}`")
                }
                Via::Process(_) => format!("start it with the same table (`--table {table}`)"),
            };
            return Err(PilError::Fingerprint {
                what: wire.what().into(),
                fix,
                table: options.table.clone(),
                got: ready.fingerprint,
                want,
            });
        }
    }
    if ready.capacity < rows {
        return Err(PilError::Capacity { what: wire.what().into(), capacity: ready.capacity, rows });
    }
    Ok(started)
}

/// What the controller must hold for a run, and its SIL twin.
pub(super) struct Holds {
    /// The space `Setup` names (on the scene's tube).
    pub(super) space: controller::StateSpace,
    pub(super) topology: Topology,
    /// Rows of the table (central rows, or node rows).
    pub(super) rows: usize,
    /// Greedy: the compiled-in policy's fingerprint the target must report.
    pub(super) fingerprint: Option<u16>,
    pub(super) twin: Twin,
    pub(super) table_name: Option<String>,
}

/// The table (greedy) or the configuration's space (learn), central or local, on `rings` rings.
pub(super) fn holds(options: &Options, rings: u32) -> Result<Holds, PilError> {
    let too_large = |rows| PilError::SpaceTooLarge { rows };
    match options.mode {
        Mode::Greedy => {
            let file = TableFile::read(&options.table).map_err(PilError::TableRead)?;
            let fit = |why| PilError::TableFit { path: options.table.clone(), why };
            let table_name = Some(options.table.display().to_string());
            let tables = tables_for(&file, rings).map_err(fit)?;
            let (space, topology) = tables.setup();
            let (rows, fingerprint, twin) = match &tables {
                Tables::Central(c) => {
                    let twin = Twin::greedy(space, &c.fixed).ok_or(too_large(space.count()))?;
                    (space.count(), table_fingerprint(space, &c.fixed), twin)
                }
                Tables::Local(l) => {
                    // A local table runs on any tube; its fingerprint is of the tube it was trained on.
                    let trained = l.space.on(file.rings).ok_or(too_large(l.space.count()))?;
                    let muscles =
                        (0..trained.count()).map(|row| l.fixed.greedy_muscle(row).unwrap_or_default());
                    let twin = Twin::nodes(l.space, Some(&l.fixed), 0).ok_or(too_large(l.space.count()))?;
                    (l.space.count(), node_fingerprint(trained.central(), muscles), twin)
                }
            };
            Ok(Holds { space, topology, rows, fingerprint: Some(fingerprint), twin, table_name })
        }
        Mode::Learn => {
            let space = options
                .config
                .validate(rings)
                .map_err(|cause| PilError::Config { name: options.config.name.clone(), cause })?;
            let warm = options.warm.as_ref();
            if options.config.controller.is_central() {
                let from = warm.and_then(|w| Some((&*w.tables.central()?.fixed, w.visits.as_deref())));
                let twin = Twin::learner(space, options.seed, from).ok_or(too_large(space.count()))?;
                return Ok(Holds {
                    space,
                    topology: Topology::Central,
                    rows: space.count(),
                    fingerprint: None,
                    twin,
                    table_name: None,
                });
            }
            let nodes = NodeSpace::new(space).ok_or(too_large(space.count()))?;
            let from = warm.and_then(|w| w.tables.local()).map(|l| &*l.fixed);
            let twin = Twin::nodes(nodes, from, options.seed).ok_or(too_large(nodes.count()))?;
            Ok(Holds {
                space,
                topology: Topology::Local,
                rows: nodes.count(),
                fingerprint: None,
                twin,
                table_name: None,
            })
        }
    }
}

/// The tables of `file` for a tube of `rings` rings as a greedy firmware holds them: a central
/// table is compiled for the tube it was trained on (`Setup` refuses another), so even a shared
/// state, whose rows fit any tube, must have been trained on this one; a local table runs on any
/// tube of at least 5 rings.
pub(crate) fn tables_for(file: &TableFile, rings: u32) -> Result<Tables, crate::table::LoadError> {
    if !file.controller.is_central() {
        return file.load_tables(rings);
    }
    if file.rings != rings {
        return Err(crate::table::LoadError::Rings { table: file.rings, scene: rings });
    }
    let (space, fixed, float) = file.load(rings)?;
    Ok(Tables::Central(Central { space, fixed, float }))
}
