//! The peristalsis controller as Cortex-M firmware: the frame loop shared by
//! the two builds (`fw-greedy`, `fw-learn`), the semihosting transport, the
//! instruction-count markers and the stack high-water mark.
//!
//! Transport: two host FIFOs opened with semihosting SYS_OPEN, `h2f`
//! (requests, read) and `f2h` (replies, written), relative to QEMU's
//! working directory, so every run gets its own pair. The semihosting
//! console (QEMU's stdout) carries the defmt log.
#![no_std]

use controller::frame::{Build, Decoder, ErrorCode, Frame, Message, SeqCheck, MAX_FRAME};
use controller::{SensorWord, StateSpace, Step};
use core::hint::black_box;
use core::sync::atomic::{compiler_fence, Ordering};
use cortex_m_semihosting::debug;
use defmt_semihosting as _;

/// What a build does with each request.
pub trait Brain {
    /// Which build this is.
    const BUILD: Build;
    /// Table rows the build holds.
    const CAPACITY: u16;
    /// `Setup`: the scene's state space and seed. Returns the fingerprint
    /// of the compiled-in policy (0 for a learner).
    fn setup(&mut self, space: StateSpace, seed: u64) -> Result<u16, ErrorCode>;
    /// `Start`: a new episode with these learning settings.
    fn start(&mut self, epsilon: u32, alpha: i32, gamma: i32, hold: u16) -> Result<(), ErrorCode>;
    /// `Sense`: one greedy step. Call the controller between [`mark_start`] and [`mark_stop`].
    fn sense(&mut self, sensor: SensorWord) -> Result<Step, ErrorCode>;
    /// `Learn`: one learning step, likewise between the markers.
    fn learn(&mut self, sensor: SensorWord, reward: i32) -> Result<Step, ErrorCode>;
    /// `End`: the episode's last reward.
    fn end(&mut self, sensor: SensorWord, reward: i32) -> Result<(), ErrorCode>;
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

mod link {
    //! Semihosting FIFOs `h2f` (read) and `f2h` (write).
    use cortex_m_semihosting::syscall;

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

        /// Fills `buf`; false at end of input (the host closed its end) or on error.
        pub fn read(&self, buf: &mut [u8]) -> bool {
            let mut done = 0;
            while done < buf.len() {
                let want = buf.len() - done;
                let Some(rest) = buf.get_mut(done..) else { return false };
                // SAFETY: SYS_READ writes at most `want` bytes into `rest`; returns bytes NOT read.
                let left = unsafe { syscall!(READ, self.input, rest.as_mut_ptr(), want) };
                if left >= want {
                    return false;
                }
                done += want - left;
            }
            true
        }

        /// Writes all of `buf`.
        pub fn write(&self, buf: &[u8]) -> bool {
            // SAFETY: SYS_WRITE reads `buf`; returns bytes NOT written.
            unsafe { syscall!(WRITE, self.output, buf.as_ptr(), buf.len()) == 0 }
        }
    }
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    #[allow(clippy::empty_loop)]
    loop {}
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    defmt::error!("panic");
    exit(false)
}

#[defmt::panic_handler]
fn defmt_panic() -> ! {
    exit(false)
}

/// The firmware: paints the stack, opens the FIFOs, measures one empty
/// window (the marker overhead), then answers frames until `Finish` or the
/// host closes the pipe.
pub fn serve<B: Brain>(brain: &mut B) -> ! {
    use link::Link;
    stack::paint();
    let Some(link) = Link::open() else {
        defmt::error!("cannot open the FIFOs h2f/f2h in QEMU's working directory");
        exit(false)
    };
    defmt::info!("peristalsis firmware {} up, {} table rows", B::BUILD, B::CAPACITY);
    // Window 0: the empty window, subtracted from every step's count by the host.
    measured(|| ());
    let mut decoder = Decoder::new();
    let mut seq = SeqCheck::new();
    let mut ready = false;
    let mut steps = 0u32;
    let mut buf = [0u8; MAX_FRAME];
    let mut out = [0u8; MAX_FRAME];
    let send = |seq: u8, msg: Message, out: &mut [u8; MAX_FRAME]| {
        let n = Frame::new(seq, msg).encode(out);
        if !link.write(out.get(..n).unwrap_or(&[])) {
            exit(false);
        }
    };
    loop {
        let want = decoder.wanted().min(MAX_FRAME);
        let Some(chunk) = buf.get_mut(..want) else { exit(false) };
        if !link.read(chunk) {
            defmt::info!("host closed the link after {} steps", steps);
            exit(true);
        }
        let mut rest: &[u8] = chunk;
        while !rest.is_empty() {
            let (used, result) = decoder.push(rest);
            rest = rest.get(used..).unwrap_or(&[]);
            let frame = match result {
                None => continue,
                Some(Err(e)) => {
                    defmt::warn!("frame error {}", e);
                    send(
                        seq.expected(),
                        Message::Error { code: e.code(), expected: seq.expected() },
                        &mut out,
                    );
                    continue;
                }
                Some(Ok(frame)) => frame,
            };
            if let Err(code) = seq.check(frame.seq) {
                defmt::warn!("frame seq {} rejected: {}, expected {}", frame.seq, code, seq.expected());
                send(frame.seq, Message::Error { code, expected: seq.expected() }, &mut out);
                continue;
            }
            let act = |r: Result<Step, ErrorCode>, steps: &mut u32| {
                r.map(|s| {
                    *steps += 1;
                    // Rows are below MAX_STATES = 257 and windows below 32.
                    Message::Act {
                        actuator: s.actuator,
                        state: s.state as u16,
                        window: s.window,
                        explored: s.explored,
                    }
                })
            };
            let reply = match frame.msg {
                Message::Setup { space, seed } => brain.setup(space, seed).map(|fingerprint| {
                    ready = true;
                    defmt::info!(
                        "setup: {} rows on {} rings, fingerprint {=u16:#06x}",
                        space.count(),
                        space.rings(),
                        fingerprint
                    );
                    Message::Ready { build: B::BUILD, capacity: B::CAPACITY, fingerprint }
                }),
                _ if !ready => Err(ErrorCode::Unexpected),
                Message::Start { epsilon, alpha, gamma, hold } => {
                    brain.start(epsilon, alpha, gamma, hold).map(|()| Message::Ack)
                }
                Message::Sense { sensor } => act(brain.sense(sensor), &mut steps),
                Message::Learn { sensor, reward } => act(brain.learn(sensor, reward), &mut steps),
                Message::End { sensor, reward } => brain.end(sensor, reward).map(|()| Message::Ack),
                Message::Finish => Ok(Message::Report { stack_bytes: stack::high_water(), steps }),
                _ => Err(ErrorCode::Unexpected),
            };
            match reply {
                Ok(msg) => {
                    send(frame.seq, msg, &mut out);
                    if let Message::Report { stack_bytes, steps } = msg {
                        defmt::info!("finish: {} steps, stack high-water {} bytes", steps, stack_bytes);
                        exit(true);
                    }
                }
                Err(code) => {
                    defmt::warn!("request {} not applied: {}", frame.msg.kind(), code);
                    send(frame.seq, Message::Error { code, expected: seq.expected() }, &mut out);
                }
            }
        }
    }
}
