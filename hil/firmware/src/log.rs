//! The defmt global logger of the QEMU builds: defmt frames written to the
//! semihosting console (QEMU's stdout), as `defmt-semihosting` writes them,
//! but with no panic path. That crate panics when the logger is taken
//! re-entrantly and its writer loops over slices; a panic on target halts the
//! muscle controller, so here a nested frame (a log from inside a log, which
//! only a fault handler could start) is dropped, and a console write that
//! fails is dropped too: the log is best effort, the frames are the product.
use core::cell::UnsafeCell;
use cortex_m_semihosting::{nr, syscall};

#[defmt::global_logger]
struct Logger;

/// The logger's state, touched only inside the critical section `acquire`
/// enters and `release` leaves (single core).
struct State {
    /// Frames open: 1 inside a frame, more while a nested one is dropped.
    depth: u32,
    restore: critical_section::RestoreState,
    encoder: defmt::Encoder,
    /// The console's handle, opened at the first frame (`None` if refused).
    console: Option<usize>,
}

struct Shared(UnsafeCell<State>);

// SAFETY: every access is inside the critical section (see `State`).
unsafe impl Sync for Shared {}

static STATE: Shared = Shared(UnsafeCell::new(State {
    depth: 0,
    restore: critical_section::RestoreState::invalid(),
    encoder: defmt::Encoder::new(),
    console: None,
}));

/// Writes `bytes` to the console; a refused or short write is dropped.
fn write_console(console: Option<usize>, bytes: &[u8]) {
    if let Some(fd) = console {
        // SAFETY: SYS_WRITE reads `bytes`; it returns the bytes not written (ignored: best effort).
        let _ = unsafe { syscall!(WRITE, fd, bytes.as_ptr(), bytes.len()) };
    }
}

/// The semihosting console, `:tt` opened for writing (as newlib's stdout).
fn open_console() -> Option<usize> {
    let name = b":tt\0";
    // SAFETY: SYS_OPEN reads `name` (NUL-terminated; the length excludes the NUL).
    let fd = unsafe { syscall!(OPEN, name.as_ptr(), nr::open::W_TRUNC, name.len() - 1) };
    ((fd as isize) >= 0).then_some(fd)
}

// SAFETY: acquire/release pair up a critical section; the state is touched only inside it.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        // SAFETY: paired with the `release` below (defmt calls them in pairs).
        let restore = unsafe { critical_section::acquire() };
        // SAFETY: inside the critical section.
        let state = unsafe { &mut *STATE.0.get() };
        state.depth = state.depth.saturating_add(1);
        if state.depth > 1 {
            // A nested frame, dropped: its section, entered inside the outer one, is left at once
            // (restoring "already inside" leaves the outer section held).
            // SAFETY: pairs with the acquire above.
            unsafe { critical_section::release(restore) };
            return;
        }
        state.restore = restore;
        if state.console.is_none() {
            state.console = open_console();
        }
        let console = state.console;
        state.encoder.start_frame(|b| write_console(console, b));
    }

    unsafe fn flush() {
        // Semihosting blocks until the host has the bytes: nothing is buffered here.
    }

    unsafe fn release() {
        // SAFETY: inside the critical section `acquire` entered.
        let state = unsafe { &mut *STATE.0.get() };
        match state.depth {
            0 => {}
            1 => {
                let console = state.console;
                state.encoder.end_frame(|b| write_console(console, b));
                state.depth = 0;
                // SAFETY: the state `acquire` saved when the outermost frame opened.
                unsafe { critical_section::release(state.restore) };
            }
            _ => state.depth -= 1,
        }
    }

    unsafe fn write(bytes: &[u8]) {
        // SAFETY: inside the critical section `acquire` entered.
        let state = unsafe { &mut *STATE.0.get() };
        if state.depth == 1 {
            let console = state.console;
            state.encoder.write(bytes, |b| write_console(console, b));
        }
    }
}
