//! Processor-in-the-loop: the plant on the host, the controller in QEMU (a
//! Cortex-M firmware from `hil/firmware`) or in any process that speaks the
//! frames of [`controller::frame`] on stdin/stdout; one frame each way per
//! control step. The same episodes run beside it in software-in-the-loop
//! (`controller::Controller` on the host, same table, same seed), and every
//! actuator word and bolus position must be bit-identical.

use crate::export::TableFile;
use crate::learner::{Config, FixedTable};
use controller::frame::{fingerprint, Build, Decoder, Frame, Message, MAX_FRAME};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, QValue, StateSpace, Step, MAX_STATES,
};
use plant::Oesophagus;
use rand_pcg::Pcg32;
use serde::Serialize;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// The workspace root (for default paths).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// The Cortex-M targets and their QEMU boards.
pub const TARGETS: [(&str, &[&str]); 3] = [
    ("thumbv7m-none-eabi", &["-cpu", "cortex-m3", "-machine", "lm3s6965evb"]),
    ("thumbv6m-none-eabi", &["-machine", "microbit"]),
    ("thumbv7em-none-eabihf", &["-machine", "mps2-an386"]),
];

/// The target names, for the command line.
pub const TARGET_NAMES: [&str; 3] = [TARGETS[0].0, TARGETS[1].0, TARGETS[2].0];

/// Greedy (inference build) or learning on target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The exported table, greedy steps (firmware `fw-greedy`).
    Greedy,
    /// Q-learning from a zero table (firmware `fw-learn`), then one greedy episode.
    Learn,
}

impl Mode {
    /// The firmware binary of this mode.
    pub fn firmware_name(self) -> &'static str {
        match self {
            Mode::Greedy => "fw-greedy",
            Mode::Learn => "fw-learn",
        }
    }
}

/// The default firmware ELF for a mode and target (where scripts/firmware-build.sh puts it).
pub fn default_firmware(mode: Mode, target: &str) -> PathBuf {
    workspace_root().join("target/embedded").join(target).join("release").join(mode.firmware_name())
}

/// The default greedy table: the project's reference table the firmware is built with.
pub fn default_table() -> PathBuf {
    workspace_root().join("hil/firmware/table/q_table.json")
}

/// Where scripts/firmware-setup.sh builds the instruction-count plugin.
pub fn default_plugin() -> PathBuf {
    match std::env::var_os("PERISTALSIS_QEMU_PLUGIN") {
        Some(p) => PathBuf::from(p),
        None => workspace_root().join("target/embedded/qemu-plugins/insncount.so"),
    }
}

/// A deliberate fault on one step's request frame (for testing the error path).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Flip one payload bit (checksum error).
    Corrupt(u32),
    /// Reuse the previous sequence number (a repeated frame).
    Repeat(u32),
    /// Skip a sequence number (a lost frame).
    Skip(u32),
}

impl std::str::FromStr for Fault {
    type Err = String;
    fn from_str(s: &str) -> Result<Fault, String> {
        let (kind, step) = s.split_once('@').ok_or("fault: KIND@STEP, KIND = corrupt | repeat | skip")?;
        let step: u32 = step.parse().map_err(|_| format!("fault: `{step}` is not a step number"))?;
        match kind {
            "corrupt" => Ok(Fault::Corrupt(step)),
            "repeat" => Ok(Fault::Repeat(step)),
            "skip" => Ok(Fault::Skip(step)),
            _ => Err(format!("fault: `{kind}` is not corrupt | repeat | skip")),
        }
    }
}

/// What runs the controller.
#[derive(Clone, Debug)]
pub enum Via {
    /// QEMU with a firmware ELF.
    Qemu {
        /// `qemu-system-arm` (or a path to it).
        qemu: String,
        /// The firmware ELF.
        firmware: PathBuf,
        /// The target triple (picks the board).
        target: String,
        /// The instruction-count plugin; `None`: no instruction counts.
        plugin: Option<PathBuf>,
        /// Keep QEMU's defmt output (raw frames) in this file.
        defmt_log: Option<PathBuf>,
    },
    /// A process speaking frames on stdin/stdout (e.g. `peristalsis controller --stdio`).
    Process(Vec<String>),
}

/// One PIL run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Greedy or learning.
    pub mode: Mode,
    /// Episodes (learning: training episodes, plus one greedy episode after).
    pub episodes: u32,
    /// Greedy: the table (a `q_table.json`); learning: not used.
    pub table: PathBuf,
    /// Learning: the configuration (its `episodes` is replaced by `episodes`).
    pub config: Config,
    /// Learning: the RNG seed.
    pub seed: u64,
    /// The controller side.
    pub via: Via,
    /// How long to wait for one reply.
    pub timeout: Duration,
    /// A fault to inject.
    pub fault: Option<Fault>,
}

/// One episode in the loop.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeReport {
    /// 0-based; in learn mode the last one is the greedy evaluation.
    pub episode: u32,
    /// `learn` or `greedy`.
    pub kind: &'static str,
    /// Bolus displacement over the episode, controller on target.
    pub final_dz: f64,
    /// The same in SIL.
    pub sil_final_dz: f64,
    /// Steps whose window was an exploring draw.
    pub explored_steps: u32,
}

/// What it costs on target.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Cost {
    /// Instructions per greedy step (QEMU plugin, window minus the empty window).
    pub greedy_instructions_mean: Option<f64>,
    /// Largest greedy step.
    pub greedy_instructions_max: Option<u64>,
    /// Instructions per learning step.
    pub learn_instructions_mean: Option<f64>,
    /// Largest learning step.
    pub learn_instructions_max: Option<u64>,
    /// The empty window (marker overhead) subtracted from each step.
    pub empty_window_instructions: Option<u64>,
    /// Instructions QEMU executed in all (boot, frames, semihosting, steps).
    pub total_instructions: Option<u64>,
    /// Flash: text + data of the ELF that ran.
    pub flash_bytes: Option<u64>,
    /// RAM: data + bss + the stack high-water mark.
    pub ram_bytes: Option<u64>,
    /// text (vector table, code, read-only data).
    pub text_bytes: Option<u64>,
    /// data (initialised RAM, copied from flash).
    pub data_bytes: Option<u64>,
    /// bss (zeroed RAM).
    pub bss_bytes: Option<u64>,
    /// Deepest stack use (stack painting).
    pub stack_bytes: Option<u64>,
}

/// The first place PIL and SIL differ.
#[derive(Clone, Debug, Serialize)]
pub struct Difference {
    /// Episode.
    pub episode: u32,
    /// Step in the episode.
    pub step: u32,
    /// What differs.
    pub what: String,
}

/// `peristalsis pil --json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Greedy or learn.
    pub mode: Mode,
    /// What ran the controller.
    pub controller: String,
    /// Target triple (QEMU) or null (process).
    pub target: Option<String>,
    /// The table (greedy).
    pub table: Option<String>,
    /// Learner configuration name (learn).
    pub config: Option<String>,
    /// Seed (learn).
    pub seed: Option<u64>,
    /// Final dz of every episode, in order.
    pub final_dz: Vec<f64>,
    /// Per episode.
    pub episodes: Vec<EpisodeReport>,
    /// Actuator words, windows, rows and bolus trajectory bit-identical to SIL.
    pub identical_to_sil: bool,
    /// The first difference, if any.
    pub first_difference: Option<Difference>,
    /// Control steps in the loop.
    pub steps: u64,
    /// Host-side wall time of one request/reply round trip (mean, µs).
    pub round_trip_us_per_step: f64,
    /// Wall time of the whole run (s).
    pub wall_seconds: f64,
    /// Cost on target.
    pub cost: Cost,
}

// ---------------------------------------------------------------------------
// ELF: marker addresses and section sizes.

struct Elf {
    symbols: Vec<(String, u32)>,
    text: u64,
    data: u64,
    bss: u64,
}

fn read_elf(path: &Path) -> Result<Elf, String> {
    let b = std::fs::read(path).map_err(|e| format!("firmware {}: {e}", path.display()))?;
    let bad = || format!("firmware {}: not a 32-bit little-endian ELF (a Cortex-M firmware)", path.display());
    if b.get(..6) != Some(&[0x7F, b'E', b'L', b'F', 1, 1][..]) {
        return Err(bad());
    }
    let u16_at = |o: usize| b.get(o..o + 2).map(|s| u16::from_le_bytes([s[0], s[1]]));
    let u32_at = |o: usize| b.get(o..o + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]));
    let shoff = u32_at(0x20).ok_or_else(bad)? as usize;
    let shentsize = usize::from(u16_at(0x2E).ok_or_else(bad)?);
    let shnum = usize::from(u16_at(0x30).ok_or_else(bad)?);
    struct Sh {
        kind: u32,
        flags: u32,
        offset: usize,
        size: usize,
        link: usize,
    }
    let mut sections = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let o = shoff + i * shentsize;
        sections.push(Sh {
            kind: u32_at(o + 4).ok_or_else(bad)?,
            flags: u32_at(o + 8).ok_or_else(bad)?,
            offset: u32_at(o + 16).ok_or_else(bad)? as usize,
            size: u32_at(o + 20).ok_or_else(bad)? as usize,
            link: u32_at(o + 24).ok_or_else(bad)? as usize,
        });
    }
    const SHT_SYMTAB: u32 = 2;
    const SHT_NOBITS: u32 = 8;
    const SHF_WRITE: u32 = 1;
    const SHF_ALLOC: u32 = 2;
    let (mut text, mut data, mut bss) = (0u64, 0u64, 0u64);
    let mut symbols = Vec::new();
    for s in &sections {
        if s.flags & SHF_ALLOC != 0 {
            let size = s.size as u64;
            match (s.kind == SHT_NOBITS, s.flags & SHF_WRITE != 0) {
                (true, _) => bss += size,
                (false, true) => data += size,
                (false, false) => text += size,
            }
        }
        if s.kind == SHT_SYMTAB {
            let strtab = sections.get(s.link).ok_or_else(bad)?;
            let strings = b.get(strtab.offset..strtab.offset + strtab.size).ok_or_else(bad)?;
            for k in 0..s.size / 16 {
                let o = s.offset + k * 16;
                let name_at = u32_at(o).ok_or_else(bad)? as usize;
                let value = u32_at(o + 4).ok_or_else(bad)?;
                let name = strings.get(name_at..).and_then(|t| t.split(|&c| c == 0).next()).unwrap_or(&[]);
                if !name.is_empty() {
                    symbols.push((String::from_utf8_lossy(name).into_owned(), value));
                }
            }
        }
    }
    Ok(Elf { symbols, text, data, bss })
}

impl Elf {
    fn symbol(&self, name: &str) -> Option<u32> {
        self.symbols.iter().find(|(n, _)| n == name).map(|&(_, v)| v & !1)
    }
}

// ---------------------------------------------------------------------------
// The wire: one request frame out, one reply frame back.

/// A controller on the other end of a byte stream.
pub struct Wire {
    tx: Box<dyn Write + Send>,
    rx: Receiver<std::io::Result<Vec<u8>>>,
    child: Child,
    decoder: Decoder,
    backlog: Vec<u8>,
    seq: u8,
    timeout: Duration,
    what: String,
    stderr_file: Option<PathBuf>,
}

fn reader_thread(mut input: impl Read + Send + 'static) -> Receiver<std::io::Result<Vec<u8>>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match input.read(&mut buf) {
                Ok(0) => {
                    let _ =
                        tx.send(Err(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "end of stream")));
                    break;
                }
                Ok(n) => {
                    if tx.send(Ok(buf[..n].to_vec())).is_err() {
                        break;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    let _ = tx.send(Err(e));
                    break;
                }
            }
        }
    });
    rx
}

/// A fresh private directory for one run's FIFOs and logs.
fn run_dir() -> Result<PathBuf, String> {
    static COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("peristalsis-pil-{}-{n}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(dir)
}

fn mkfifo(path: &Path) -> Result<(), String> {
    let status = Command::new("mkfifo")
        .arg(path)
        .status()
        .map_err(|e| format!("mkfifo (coreutils) to make the QEMU link: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("mkfifo {} failed", path.display()))
    }
}

/// QEMU found and runnable, else a message that says how to get it.
pub fn check_qemu(qemu: &str) -> Result<(), String> {
    match Command::new(qemu).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(format!("QEMU `{qemu} --version` failed ({s})")),
        Err(e) => Err(format!(
            "QEMU `{qemu}` not found ({e}): install it with `bash scripts/firmware-setup.sh` (Debian: apt-get install qemu-system-arm)"
        )),
    }
}

struct QemuRun {
    dir: PathBuf,
    insn_log: Option<PathBuf>,
}

impl Wire {
    /// Starts QEMU on `firmware` and opens the FIFO pair.
    fn qemu(
        qemu: &str,
        firmware: &Path,
        target: &str,
        plugin: Option<(&Path, u32, u32)>,
        defmt_log: Option<&Path>,
        timeout: Duration,
    ) -> Result<(Wire, QemuRun), String> {
        let board = TARGETS
            .iter()
            .find(|(t, _)| *t == target)
            .map(|(_, b)| *b)
            .ok_or_else(|| format!("target {target}: expected one of {}", TARGET_NAMES.join(", ")))?;
        let dir = run_dir()?;
        let (h2f, f2h) = (dir.join("h2f"), dir.join("f2h"));
        mkfifo(&h2f)?;
        mkfifo(&f2h)?;
        let stdout_path = defmt_log.map(Path::to_path_buf).unwrap_or_else(|| dir.join("defmt.bin"));
        let stdout =
            std::fs::File::create(&stdout_path).map_err(|e| format!("{}: {e}", stdout_path.display()))?;
        let stderr_path = dir.join("qemu.stderr");
        let stderr =
            std::fs::File::create(&stderr_path).map_err(|e| format!("{}: {e}", stderr_path.display()))?;
        let mut cmd = Command::new(qemu);
        cmd.args(board)
            .args(["-display", "none", "-monitor", "none", "-serial", "none"])
            .args(["-semihosting-config", "enable=on,target=native"]);
        let mut insn_log = None;
        if let Some((so, start, stop)) = plugin {
            let log = dir.join("insncount.log");
            cmd.arg("-plugin").arg(format!("{},start={start:#x},stop={stop:#x},verbose=on", so.display()));
            cmd.args(["-d", "plugin", "-D"]).arg(&log);
            insn_log = Some(log);
        }
        let firmware_abs =
            std::fs::canonicalize(firmware).map_err(|e| format!("firmware {}: {e}", firmware.display()))?;
        cmd.arg("-kernel")
            .arg(&firmware_abs)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr);
        let mut child = cmd.spawn().map_err(|e| format!("starting QEMU `{qemu}`: {e}"))?;
        // The firmware opens h2f for reading, then f2h for writing. Opening
        // h2f without blocking until QEMU has it open tells a dead QEMU from
        // a slow one; then it is reopened blocking.
        let rx_path = f2h.clone();
        let (open_tx, open_rx) = mpsc::channel();
        std::thread::spawn(move || {
            let r = std::fs::File::open(&rx_path);
            let _ = open_tx.send(r);
        });
        let deadline = Instant::now() + timeout;
        loop {
            use std::os::unix::fs::OpenOptionsExt;
            const O_NONBLOCK: i32 = 0o4000;
            if std::fs::OpenOptions::new().write(true).custom_flags(O_NONBLOCK).open(&h2f).is_ok() {
                break;
            }
            if let Ok(Some(status)) = child.try_wait() {
                let err = std::fs::read_to_string(&stderr_path).unwrap_or_default();
                return Err(format!(
                    "QEMU exited ({status}) before the firmware opened its link: {}",
                    err.trim()
                ));
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                return Err(format!(
                    "the firmware {} did not open its link within {timeout:?}",
                    firmware.display()
                ));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let tx = std::fs::OpenOptions::new()
            .write(true)
            .open(&h2f)
            .map_err(|e| format!("{}: {e}", h2f.display()))?;
        let rx_file = match open_rx.recv_timeout(timeout) {
            Ok(Ok(f)) => f,
            Ok(Err(e)) => return Err(format!("{}: {e}", f2h.display())),
            Err(_) => {
                let _ = child.kill();
                return Err("the firmware did not open its reply FIFO".into());
            }
        };
        let wire = Wire {
            tx: Box::new(tx),
            rx: reader_thread(rx_file),
            child,
            decoder: Decoder::new(),
            backlog: Vec::new(),
            seq: 0,
            timeout,
            what: format!("firmware {}", firmware.display()),
            stderr_file: Some(stderr_path),
        };
        Ok((wire, QemuRun { dir, insn_log }))
    }

    /// Starts a process that speaks frames on stdin/stdout.
    fn process(argv: &[String], timeout: Duration) -> Result<Wire, String> {
        let (program, args) = argv.split_first().ok_or("no controller command")?;
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("starting controller `{program}`: {e}"))?;
        let tx = child.stdin.take().ok_or("controller stdin")?;
        let rx = child.stdout.take().ok_or("controller stdout")?;
        Ok(Wire {
            tx: Box::new(tx),
            rx: reader_thread(rx),
            child,
            decoder: Decoder::new(),
            backlog: Vec::new(),
            seq: 0,
            timeout,
            what: format!("controller `{}`", argv.join(" ")),
            stderr_file: None,
        })
    }

    fn died(&mut self) -> String {
        let status = match self.child.try_wait() {
            Ok(Some(s)) => format!("exited ({s})"),
            _ => "is still running".into(),
        };
        let err = self.stderr_file.as_ref().and_then(|p| std::fs::read_to_string(p).ok()).unwrap_or_default();
        let err =
            err.lines().filter(|l| !l.contains("Timer with period zero")).collect::<Vec<_>>().join("; ");
        if err.is_empty() {
            format!("{} {status}", self.what)
        } else {
            format!("{} {status}: {err}", self.what)
        }
    }

    /// Sends `msg` (with an optional fault) and returns the reply.
    fn request(&mut self, msg: Message, fault: Option<Fault>) -> Result<Message, String> {
        let mut seq = self.seq;
        match fault {
            Some(Fault::Repeat(_)) => seq = seq.wrapping_sub(1),
            Some(Fault::Skip(_)) => seq = seq.wrapping_add(1),
            _ => {}
        }
        self.seq = self.seq.wrapping_add(1);
        let mut buf = [0u8; MAX_FRAME];
        let n = Frame::new(seq, msg).encode(&mut buf);
        if let Some(Fault::Corrupt(_)) = fault {
            buf[5] ^= 0x10;
        }
        if self.tx.write_all(&buf[..n]).and_then(|()| self.tx.flush()).is_err() {
            return Err(format!("cannot send to the {}", self.died()));
        }
        let deadline = Instant::now() + self.timeout;
        let frame = loop {
            if !self.backlog.is_empty() {
                let (used, out) = self.decoder.push(&self.backlog);
                self.backlog.drain(..used);
                match out {
                    Some(Ok(f)) => break f,
                    Some(Err(e)) => {
                        return Err(format!("frame error in a reply from the {}: {e}", self.what))
                    }
                    None => continue,
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(Ok(bytes)) => self.backlog.extend(bytes),
                Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(Duration::from_millis(50));
                    return Err(format!("no reply: the {}", self.died()));
                }
                Err(RecvTimeoutError::Timeout) => {
                    let timeout = self.timeout;
                    return Err(format!("no reply within {timeout:?} from the {}", self.died()));
                }
            }
        };
        if frame.seq != seq {
            return Err(format!(
                "frame error: reply seq {} to request seq {seq} from the {} (a lost or repeated reply)",
                frame.seq, self.what
            ));
        }
        match frame.msg {
            Message::Error { code, expected } => Err(format!(
                "frame error reported by the {}: {} (request seq {seq}, it expected seq {expected}); the frame was not applied",
                self.what,
                code.describe()
            )),
            m if !m.is_reply() => Err(format!("frame error: the {} sent a request kind {:#04x}", self.what, m.kind())),
            m => Ok(m),
        }
    }

    /// Waits for the controller to exit after `Finish`.
    fn finish(mut self) -> Result<(), String> {
        drop(self.tx);
        let deadline = Instant::now() + self.timeout;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) if s.success() => return Ok(()),
                Ok(Some(s)) => return Err(format!("the {} exited with {s} after the run", self.what)),
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
                _ => {
                    let _ = self.child.kill();
                    return Err(format!("the {} did not exit after the run", self.what));
                }
            }
        }
    }
}

impl Drop for QemuRun {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

// ---------------------------------------------------------------------------
// The same controller in SIL.

enum Sil {
    Greedy(Box<Controller<DefaultFixed, MAX_STATES>>),
    Learn {
        controller: Box<Controller<DefaultFixed, MAX_STATES>>,
        rng: Pcg32,
        params: Params<DefaultFixed>,
        epsilon: Epsilon,
        exploration: Exploration,
    },
}

impl Sil {
    fn controller(&mut self) -> &mut Controller<DefaultFixed, MAX_STATES> {
        match self {
            Sil::Greedy(c) => c,
            Sil::Learn { controller, .. } => controller,
        }
    }
}

/// The `Start` of episode `episode` of a learning run, as the host sends it.
fn learning_start(config: &Config, episode: u32) -> (Params<DefaultFixed>, Epsilon, Exploration) {
    let params = Params::<DefaultFixed>::from_f64(config.alpha_at(episode), config.gamma);
    (params, config.epsilon(episode), config.exploration())
}

/// One PIL run against `start` (the scene's episode start).
pub fn run(start: &Oesophagus, options: &Options) -> Result<Report, String> {
    let clock = Instant::now();
    let rings = start.scene().rings;
    let steps = start.scene().steps;
    // What the controller must hold: the table (greedy) or the configuration's space (learn).
    let (space, sil, table_name, fixed) = match options.mode {
        Mode::Greedy => {
            let file = TableFile::read(&options.table).map_err(|e| format!("--table {e}"))?;
            let (space, fixed, _) = file
                .load(rings)
                .map_err(|e| format!("--table {}: does not fit the scene: {e}", options.table.display()))?;
            let controller = Controller::new(space, *fixed).ok_or("table: state space too large")?;
            (space, Sil::Greedy(Box::new(controller)), Some(options.table.display().to_string()), Some(fixed))
        }
        Mode::Learn => {
            let space = options
                .config
                .validate(rings)
                .map_err(|e| format!("--config {}: {e}", options.config.name))?;
            let controller = Controller::new(space, QTable::new()).ok_or("state space too large")?;
            let (params, epsilon, exploration) = learning_start(&options.config, 0);
            let rng = Pcg32::seed_from_u64(options.seed);
            (
                space,
                Sil::Learn { controller: Box::new(controller), rng, params, epsilon, exploration },
                None,
                None,
            )
        }
    };
    let mut sil = sil;

    // Start the controller side.
    let mut elf = None;
    let (mut wire, qemu_run, controller_name, target) = match &options.via {
        Via::Qemu { qemu, firmware, target, plugin, defmt_log } => {
            check_qemu(qemu)?;
            if !firmware.exists() {
                return Err(format!(
                    "firmware {} not found: build it with `bash scripts/firmware-build.sh{}` (after `bash scripts/firmware-setup.sh`)",
                    firmware.display(),
                    if target == TARGETS[0].0 { String::new() } else { format!(" {target}") }
                ));
            }
            let e = read_elf(firmware)?;
            let marks = match plugin {
                Some(p) => {
                    if !p.exists() {
                        return Err(format!(
                            "instruction-count plugin {} not found: build it with `bash scripts/firmware-setup.sh` (or pass --no-cost)",
                            p.display()
                        ));
                    }
                    let s = e.symbol("insn_mark_start").ok_or("firmware has no insn_mark_start symbol")?;
                    let t = e.symbol("insn_mark_stop").ok_or("firmware has no insn_mark_stop symbol")?;
                    Some((p.as_path(), s, t))
                }
                None => None,
            };
            let (w, q) = Wire::qemu(qemu, firmware, target, marks, defmt_log.as_deref(), options.timeout)?;
            elf = Some(e);
            (w, Some(q), format!("qemu {}", firmware.display()), Some(target.clone()))
        }
        Via::Process(argv) => (Wire::process(argv, options.timeout)?, None, argv.join(" "), None),
    };

    let want_build = match options.mode {
        Mode::Greedy => None,
        Mode::Learn => Some(Build::Learn),
    };
    match wire.request(Message::Setup { space, seed: options.seed }, None) {
        Ok(Message::Ready { build, capacity, fingerprint: got }) => {
            if want_build.is_some_and(|b| b != build) {
                return Err(format!("the {} is a {build:?} build; --mode learn needs fw-learn", wire.what));
            }
            if let Some(fixed) = &fixed {
                let want =
                    fingerprint(&space, (0..space.count()).map(|s| fixed.greedy(s).unwrap_or_default()));
                if got != want {
                    return Err(format!(
                        "the {} holds a different table than {} (policy fingerprint {got:#06x}, the table's {want:#06x}): \
                         rebuild it with `bash scripts/firmware-build.sh --table {}`",
                        wire.what,
                        options.table.display(),
                        options.table.display()
                    ));
                }
            }
            if usize::from(capacity) < space.count() {
                return Err(format!(
                    "the {} holds {capacity} rows, the state space has {}",
                    wire.what,
                    space.count()
                ));
            }
        }
        Ok(other) => return Err(format!("frame error: the {} answered Setup with {other:?}", wire.what)),
        Err(e) if e.contains("does not fit") => {
            return Err(format!(
                "{e}: the scene's state space {space:?} is not the one this controller was built for"
            ))
        }
        Err(e) => return Err(e),
    }

    let total_episodes = match options.mode {
        Mode::Greedy => options.episodes,
        Mode::Learn => options.episodes + 1,
    };
    let mut episodes = Vec::new();
    let mut kinds: Vec<bool> = Vec::new(); // per step request: true = learning step
    let mut first_difference: Option<Difference> = None;
    let mut round_trip = Duration::ZERO;
    let mut step_index = 0u32;
    let differ = |episode: u32, step: u32, what: String, slot: &mut Option<Difference>| {
        if slot.is_none() {
            *slot = Some(Difference { episode, step, what });
        }
    };
    for episode in 0..total_episodes {
        let learning = options.mode == Mode::Learn && episode < options.episodes;
        let (epsilon, params, exploration) = if learning {
            let (params, epsilon, exploration) = learning_start(&options.config, episode);
            if let Sil::Learn { params: p, epsilon: e, exploration: x, .. } = &mut sil {
                (*p, *e, *x) = (params, epsilon, exploration);
            }
            (epsilon, params, exploration)
        } else {
            (
                Epsilon::ZERO,
                Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO },
                Exploration::PerStep,
            )
        };
        sil.controller().reset();
        match wire.request(Message::Start { epsilon, params, exploration }, None)? {
            Message::Ack => {}
            other => return Err(format!("frame error: Start answered with {other:?}")),
        }
        let (mut plant, mut sil_plant) = (start.clone(), start.clone());
        let z0 = plant.bolus_position().z;
        let (mut sensor, mut reward) = (plant.sense(), 0.0f64);
        let (mut sil_sensor, mut sil_reward) = (sensor, 0.0f64);
        let mut explored_steps = 0;
        for step in 0..steps {
            let msg = if learning {
                Message::Learn { sensor, reward: DefaultFixed::from_f64(reward) }
            } else {
                Message::Sense { sensor }
            };
            let fault = options.fault.filter(|f| match *f {
                Fault::Corrupt(k) | Fault::Repeat(k) | Fault::Skip(k) => k == step_index,
            });
            let t = Instant::now();
            let reply = wire.request(msg, fault)?;
            round_trip += t.elapsed();
            step_index += 1;
            kinds.push(learning);
            let Message::Act { actuator, state, window, explored } = reply else {
                return Err(format!("frame error: a step answered with {reply:?}"));
            };
            let sil_step: Step = match &mut sil {
                Sil::Learn { controller, rng, params, epsilon, exploration } if learning => controller
                    .learn_step_with(
                        sil_sensor,
                        DefaultFixed::from_f64(sil_reward),
                        params,
                        *epsilon,
                        *exploration,
                        rng,
                    ),
                other => other.controller().greedy_step(sil_sensor),
            };
            let pil_step = Step { state: usize::from(state), window, actuator, explored };
            if pil_step != sil_step {
                differ(
                    episode,
                    step,
                    format!("target {pil_step:?}, SIL {sil_step:?}"),
                    &mut first_difference,
                );
            }
            explored_steps += u32::from(explored);
            let outcome = plant.step(actuator).map_err(|e| e.to_string())?;
            let sil_outcome = sil_plant.step(sil_step.actuator).map_err(|e| e.to_string())?;
            if plant.bolus_position().z.to_bits() != sil_plant.bolus_position().z.to_bits() {
                differ(episode, step, "bolus position".into(), &mut first_difference);
            }
            (sensor, reward) = (outcome.sensor, outcome.dz);
            (sil_sensor, sil_reward) = (sil_outcome.sensor, sil_outcome.dz);
        }
        match wire.request(Message::End { sensor, reward: DefaultFixed::from_f64(reward) }, None)? {
            Message::Ack => {}
            other => return Err(format!("frame error: End answered with {other:?}")),
        }
        if let Sil::Learn { controller, params, .. } = &mut sil {
            if learning {
                controller.end_episode(sil_sensor, DefaultFixed::from_f64(sil_reward), params);
            }
        }
        episodes.push(EpisodeReport {
            episode,
            kind: if learning { "learn" } else { "greedy" },
            final_dz: plant.bolus_position().z - z0,
            sil_final_dz: sil_plant.bolus_position().z - z0,
            explored_steps,
        });
    }
    let Message::Report { stack_bytes, steps: answered } = wire.request(Message::Finish, None)? else {
        return Err("frame error: Finish not answered with a report".into());
    };
    if answered != step_index {
        return Err(format!("the controller answered {answered} steps, the host sent {step_index}"));
    }
    wire.finish()?;

    let mut cost = Cost::default();
    if let Some(e) = &elf {
        cost.text_bytes = Some(e.text);
        cost.data_bytes = Some(e.data);
        cost.bss_bytes = Some(e.bss);
        cost.stack_bytes = Some(u64::from(stack_bytes));
        cost.flash_bytes = Some(e.text + e.data);
        cost.ram_bytes = Some(e.data + e.bss + u64::from(stack_bytes));
    }
    if let Some(log) = qemu_run.as_ref().and_then(|q| q.insn_log.as_ref()) {
        let text =
            std::fs::read_to_string(log).map_err(|e| format!("instruction counts {}: {e}", log.display()))?;
        let mut windows = Vec::new();
        for line in text.lines() {
            let mut words = line.split_whitespace();
            match (words.next(), words.next()) {
                (Some("insncount:"), Some("window")) => {
                    if let Some(c) = words.nth(1).and_then(|c| c.parse::<u64>().ok()) {
                        windows.push(c);
                    }
                }
                (Some("insncount:"), Some("total")) => {
                    cost.total_instructions = words.next().and_then(|t| t.parse().ok())
                }
                _ => {}
            }
        }
        if windows.len() != kinds.len() + 1 {
            return Err(format!(
                "instruction counts: {} windows for {} steps (+1 empty window) in {}",
                windows.len(),
                kinds.len(),
                log.display()
            ));
        }
        let empty = windows[0];
        cost.empty_window_instructions = Some(empty);
        let stats = |learn: bool| {
            let v: Vec<u64> = windows[1..]
                .iter()
                .zip(&kinds)
                .filter(|(_, &k)| k == learn)
                .map(|(&w, _)| w.saturating_sub(empty))
                .collect();
            if v.is_empty() {
                (None, None)
            } else {
                (Some(v.iter().sum::<u64>() as f64 / v.len() as f64), v.iter().max().copied())
            }
        };
        (cost.greedy_instructions_mean, cost.greedy_instructions_max) = stats(false);
        (cost.learn_instructions_mean, cost.learn_instructions_max) = stats(true);
    }
    drop(qemu_run);

    let identical_to_sil = first_difference.is_none();
    Ok(Report {
        mode: options.mode,
        controller: controller_name,
        target,
        table: table_name,
        config: (options.mode == Mode::Learn).then(|| options.config.name.clone()),
        seed: (options.mode == Mode::Learn).then_some(options.seed),
        final_dz: episodes.iter().map(|e| e.final_dz).collect(),
        episodes,
        identical_to_sil,
        first_difference,
        steps: u64::from(step_index),
        round_trip_us_per_step: round_trip.as_secs_f64() * 1e6 / f64::from(step_index.max(1)),
        wall_seconds: clock.elapsed().as_secs_f64(),
        cost,
    })
}

/// A table as a greedy fingerprint (for `controller --stdio`).
pub fn table_fingerprint(space: StateSpace, table: &FixedTable) -> u16 {
    fingerprint(&space, (0..space.count()).map(|s| table.greedy(s).unwrap_or_default()))
}
