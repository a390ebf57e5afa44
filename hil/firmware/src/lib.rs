//! The peristalsis controller as Cortex-M firmware: what the two builds
//! (`fw-greedy`, `fw-learn`) share beyond the controller crate's
//! frame serving ([`controller::frame::serve`]): the semihosting link, the
//! instruction-count markers and the stack high-water mark.
//!
//! Transport: two host FIFOs opened with semihosting SYS_OPEN, `h2f`
//! (requests, read) and `f2h` (replies, written), relative to QEMU's
//! working directory, so every run gets its own pair. The semihosting
//! console (QEMU's stdout) carries the defmt log.
//!
//! Without the FIFOs (`cargo run` in `hil/firmware`, no `peristalsis pil`
//! around it) the firmware runs [`self_test`] instead and exits with its
//! result, so QEMU's exit status says whether the build works.
//!
//! With the feature `rtt` (a real board, e.g. `board-stm32f4`) the same
//! frames go over RTT channels through the debug probe instead (`rtt`
//! module): the log too, and panics go to `panic-probe`.
#![no_std]

pub use controller::frame::Brain;
use controller::frame::{Ended, Frame, Link, Message};
use controller::{
    ActuatorWord, DefaultFixed, Epsilon, Exploration, Muscle, NodeSpace, Params, SensorWord, Side,
    StateSpace, Topology, Window, REACH,
};
use core::hint::black_box;
use core::sync::atomic::{compiler_fence, Ordering};
#[cfg(not(feature = "rtt"))]
use cortex_m_semihosting::debug;
#[cfg(not(feature = "rtt"))]
mod log;

#[cfg(feature = "rtt")]
mod rtt;
#[cfg(feature = "rtt")]
pub use rtt::serve;

/// The build's ring capacity (the local builds' tube length limit: `PERISTALSIS_RINGS`, build.rs).
pub mod capacity {
    include!(concat!(env!("OUT_DIR"), "/capacity.rs"));

    // The controller's bus words are `PERISTALSIS_BUS_RINGS` wide (scripts/firmware-build.sh sets
    // it from `PERISTALSIS_RINGS`, rounded up to whole words; default 1024).
    const _: () = assert!(
        RINGS <= controller::MAX_RINGS as usize,
        "PERISTALSIS_RINGS is past the bus: build with PERISTALSIS_BUS_RINGS >= it (scripts/firmware-build.sh)"
    );
}

static mut MARK: u32 = 0;

/// Start of an instruction-count window (its address goes to the QEMU plugin).
#[no_mangle]
#[inline(never)]
pub extern "C" fn insn_mark_start() {
    // SAFETY: single core, no interrupts touch MARK; a volatile store keeps the call.
    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MARK), 1) };
    compiler_fence(Ordering::SeqCst);
}

/// End of an instruction-count window (a different body, so LLVM keeps two functions).
#[no_mangle]
#[inline(never)]
pub extern "C" fn insn_mark_stop() {
    compiler_fence(Ordering::SeqCst);
    // SAFETY: as above.
    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MARK), 2) };
}

/// Runs `f` between the two markers.
#[inline(always)]
pub fn measured<T>(f: impl FnOnce() -> T) -> T {
    insn_mark_start();
    let r = black_box(f());
    insn_mark_stop();
    r
}

mod stack {
    //! Stack high-water mark by painting: at boot every free RAM word below
    //! the stack pointer gets a pattern; the deepest overwritten word is the
    //! most stack ever used.
    const PAINT: u32 = 0x5AC3_5AC3;
    extern "C" {
        static mut __sheap: u32; // first free RAM word after .bss (cortex-m-rt)
        static _stack_start: u32; // initial stack pointer = top of RAM (cortex-m-rt)
    }

    fn bottom() -> *mut u32 {
        // SAFETY: only the symbol's address is taken.
        core::ptr::addr_of_mut!(__sheap)
    }
    fn top() -> usize {
        // SAFETY: only the symbol's address is taken.
        core::ptr::addr_of!(_stack_start) as usize
    }

    /// Paints from the end of .bss to 64 bytes below the current stack pointer.
    pub fn paint() {
        let sp = cortex_m::register::msp::read() as usize;
        let mut p = bottom();
        while (p as usize) + 64 < sp {
            // SAFETY: free RAM between the heap start and the live stack; nothing uses it yet.
            unsafe {
                p.write_volatile(PAINT);
                p = p.add(1);
            }
        }
    }

    /// Bytes of stack used at most so far.
    pub fn high_water() -> u32 {
        let mut p = bottom();
        let top = top();
        // SAFETY: reads RAM words between the heap start and the top of RAM.
        while (p as usize) < top && unsafe { p.read_volatile() } == PAINT {
            p = unsafe { p.add(1) };
        }
        (top - p as usize) as u32
    }
}

/// Why a link to the host failed: a reply could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinkDown;

/// The instruction-count markers and the stack high-water mark, as the
/// learning [`controller::frame::Learner`] measures its steps.
pub struct Markers;

#[cfg(feature = "learn")]
impl controller::frame::Meter for Markers {
    #[inline(always)]
    fn measure<T>(f: impl FnOnce() -> T) -> T {
        measured(f)
    }
    fn stack_bytes() -> u32 {
        stack::high_water()
    }
}

/// Logs the replies worth a line: a request not applied, the `Finish` report.
fn log_reply(reply: &Frame) {
    match reply.msg {
        Message::Error { code, expected } => {
            defmt::warn!("request seq {} not applied: {}, expected seq {}", reply.seq, code, expected)
        }
        Message::Report { stack_bytes, steps } => {
            defmt::info!("finish: {} steps, stack high-water {} bytes", steps, stack_bytes)
        }
        _ => {}
    }
}

/// One frame session on `link`: measures the empty window first (the marker
/// overhead, subtracted from every step's count by the host), then
/// [`controller::frame::serve`] until `Finish` or the end of the link.
fn serve_frames<B: Brain, L: Link<Error = LinkDown>>(brain: &mut B, link: &mut L) -> Result<Ended, LinkDown> {
    measured(|| ());
    let served = controller::frame::serve(link, brain)?;
    if served.ended == Ended::Closed {
        defmt::info!("host closed the link after {} steps", served.steps);
    }
    Ok(served.ended)
}

#[cfg(not(feature = "rtt"))]
mod link {
    //! Semihosting FIFOs `h2f` (read) and `f2h` (write).
    use cortex_m_semihosting::syscall;

    /// Empty reads in a row that mean the host has closed the link.
    pub const EMPTY_READS_AT_EOF: u32 = 1000;

    pub struct Link {
        input: usize,
        output: usize,
    }

    fn open(name: &[u8], mode: usize) -> Option<usize> {
        // SAFETY: SYS_OPEN reads `name` (NUL-terminated; the length excludes the NUL).
        let fd = unsafe { syscall!(OPEN, name.as_ptr(), mode, name.len() - 1) };
        ((fd as isize) >= 0).then_some(fd)
    }

    impl Link {
        /// Opens the FIFOs in the host's order: requests first (mode "rb"), replies ("wb").
        pub fn open() -> Option<Link> {
            let input = open(b"h2f\0", 1)?;
            let output = open(b"f2h\0", 5)?;
            Some(Link { input, output })
        }
    }

    impl controller::frame::Link for Link {
        type Error = super::LinkDown;

        /// Fills `buf`; 0 only at a real end of input (the host closed
        /// its end) or on an error. A FIFO may return fewer bytes than asked,
        /// or none while the host is between writes: a short read goes on
        /// reading, and only [`EMPTY_READS_AT_EOF`] empty reads in a row are
        /// taken as the end (at end of file each returns at once).
        fn read(&mut self, buf: &mut [u8]) -> Result<usize, super::LinkDown> {
            let mut done = 0;
            let mut empty = 0;
            while let Some(rest) = buf.get_mut(done..).filter(|rest| !rest.is_empty()) {
                let want = rest.len();
                // SAFETY: SYS_READ writes at most `want` bytes into `rest`; returns bytes NOT read.
                let left = unsafe { syscall!(READ, self.input, rest.as_mut_ptr(), want) };
                // More than asked for is an error (a negative return).
                let got = want.wrapping_sub(left);
                empty = if got == 0 { empty + 1 } else { 0 };
                if got > want || empty >= EMPTY_READS_AT_EOF {
                    return Ok(0);
                }
                done += got;
            }
            Ok(done)
        }

        /// Writes all of `buf`.
        fn write(&mut self, buf: &[u8]) -> Result<(), super::LinkDown> {
            // SAFETY: SYS_WRITE reads `buf`; returns bytes NOT written.
            let left = unsafe { syscall!(WRITE, self.output, buf.as_ptr(), buf.len()) };
            if left == 0 {
                Ok(())
            } else {
                Err(super::LinkDown)
            }
        }

        fn replied(&mut self, reply: &controller::frame::Frame) {
            super::log_reply(reply);
        }
    }
}

#[cfg(not(feature = "rtt"))]
fn exit(ok: bool) -> ! {
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    #[allow(clippy::empty_loop)]
    loop {}
}

#[cfg(not(feature = "rtt"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    defmt::error!("panic");
    exit(false)
}

#[cfg(not(feature = "rtt"))]
#[defmt::panic_handler]
fn defmt_panic() -> ! {
    exit(false)
}

/// The row a state space gives ring `ring` firing for the `dwell`-th step in
/// a row, one-bit word (behind): the controller's definition
/// ([`StateSpace::row`]: bucket = edges <= dwell, counted afresh), independent
/// of the incremental trackers this self-test checks on target. `None` past the tube.
fn expected_row(space: &StateSpace, ring: u32, dwell: u16) -> Option<usize> {
    space.row(ring, dwell, controller::Side::Behind)
}

/// The standalone check: `Setup` with `space`, `Start` greedy, then one
/// synthetic episode of greedy steps (ring r fires for `r % 9 + 1` steps in
/// turn, up the whole tube, then nothing fires). Every step's row must be the
/// state space's definition's ([`expected_row`]), its window `window_of(row)` where the build
/// knows it (the compiled table), and its actuator word that window placed
/// around the firing ring. Returns the steps checked, or the first failing one.
pub fn self_test<B: Brain>(
    brain: &mut B,
    space: StateSpace,
    window_of: impl Fn(usize) -> Option<Window>,
) -> Result<u32, u32> {
    start_greedy(brain, space, Topology::Central)?;
    let mut steps = 0u32;
    let mut check = |sensor: SensorWord, row: usize| {
        steps += 1;
        let Ok(step) = brain.sense(&sensor) else { return Err(steps) };
        let window_ok = window_of(row).is_none_or(|w| w == step.window);
        let actuator_ok = step.actuator == step.window.actuate(sensor, space.rings());
        if step.state == row && window_ok && actuator_ok {
            Ok(())
        } else {
            defmt::error!("self-test step {}: row {}, expected {}", steps, step.state, row);
            Err(steps)
        }
    };
    for ring in 0..space.rings() {
        let Some(sensor) = SensorWord::firing(ring) else { return Err(steps) };
        for dwell in 1..=(ring % 9 + 1) as u16 {
            let Some(row) = expected_row(&space, ring, dwell) else { return Err(steps) };
            check(sensor, row)?;
        }
    }
    check(SensorWord::NONE, space.none_index())?;
    Ok(steps)
}

/// `Setup` of `space` with `topology`, then a greedy `Start`; `Err(0)` if either is refused.
fn start_greedy<B: Brain>(brain: &mut B, space: StateSpace, topology: Topology) -> Result<(), u32> {
    brain.setup(space, topology, 1).map_err(|_| 0u32)?;
    let params = Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO };
    brain.start(Epsilon::ZERO, params, Exploration::PerStep).map_err(|_| 0u32)
}

/// The standalone check of a local build: `Setup` (local) with `nodes`'s
/// space, `Start` greedy, then the synthetic episode of [`self_test`]. Every
/// step's actuator word must be the definition's: ring r firing alone for
/// the `dwell`-th step, the node at offset k (-2..=2, round the tube) sees
/// pattern bit `2 - k` ([`NodeSpace::row`] with the dwell's bucket, behind)
/// and contracts iff `muscle_of(row)` does; every other node relaxes.
/// Returns the steps checked, or the first failing one.
pub fn self_test_nodes<B: Brain>(
    brain: &mut B,
    nodes: NodeSpace,
    muscle_of: impl Fn(usize) -> Muscle,
) -> Result<u32, u32> {
    let central = *nodes.central();
    start_greedy(brain, central, Topology::Local)?;
    let rings = nodes.rings();
    let mut steps = 0u32;
    for ring in 0..rings {
        let Some(sensor) = SensorWord::firing(ring) else { return Err(steps) };
        for dwell in 1..=(ring % 9 + 1) as u16 {
            steps += 1;
            let mut want = ActuatorWord::RELAXED;
            for bit in 0..=2 * REACH {
                // The node `REACH - bit` rings past the firing one sees it at pattern bit `bit`.
                let node = (ring + rings + REACH - bit) % rings;
                let row = nodes.row(1 << bit, central.bucket(dwell), Side::Behind).ok_or(steps)?;
                if muscle_of(row).contracts() {
                    want = want.with(node);
                }
            }
            let Ok(step) = brain.sense(&sensor) else { return Err(steps) };
            if step.actuator != want {
                defmt::error!(
                    "self-test step {}: ring {} dwell {}: not the node rows' word",
                    steps,
                    ring,
                    dwell
                );
                return Err(steps);
            }
        }
    }
    steps += 1;
    match brain.sense(&SensorWord::NONE) {
        Ok(step) if step.actuator == ActuatorWord::RELAXED => Ok(steps),
        _ => Err(steps),
    }
}

/// A self-test's result, logged, then exit with it.
#[cfg(not(feature = "rtt"))]
fn run_self_test(result: Result<u32, u32>) -> ! {
    match result {
        Ok(steps) => {
            defmt::info!("self-test passed: {} steps", steps);
            exit(true)
        }
        Err(step) => {
            defmt::error!("self-test FAILED at step {}", step);
            exit(false)
        }
    }
}

/// Bytes of stack used at most so far (for a [`Brain::stack_bytes`]).
pub fn stack_bytes() -> u32 {
    stack::high_water()
}

/// The firmware: paints the stack, opens the FIFOs, measures one empty
/// window (the marker overhead), then serves frames
/// ([`controller::frame::serve`]) until `Finish` or the host closes the pipe.
/// The brain is borrowed, not moved: it holds the table, most of the RAM.
/// Without the FIFOs it runs `self_test` ([`self_test`] or
/// [`self_test_nodes`] on the build's space; see the crate doc).
#[cfg(not(feature = "rtt"))]
pub fn serve<B: Brain>(brain: &mut B, self_test: impl FnOnce(&mut B) -> Result<u32, u32>) -> ! {
    stack::paint();
    let Some(mut link) = link::Link::open() else {
        defmt::info!("no host link (FIFOs h2f/f2h): self-test");
        run_self_test(self_test(brain))
    };
    defmt::info!("peristalsis firmware {} up, {} table rows", B::BUILD, B::CAPACITY);
    exit(serve_frames(brain, &mut link).is_ok())
}
