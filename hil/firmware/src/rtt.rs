//! The real-board transport (feature `rtt`): frames and the defmt log over
//! RTT, the debug probe's view into RAM, so a board needs no UART, no HAL
//! and no semihosting. Channels:
//!
//! | channel | name | what |
//! | --- | --- | --- |
//! | up 0 | `defmt` | the defmt log (`probe-rs run` decodes it with the ELF) |
//! | up 1 | `frames` | replies, blocking while full (lock-step: the host reads each) |
//! | down 0 | `frames` | requests |
//!
//! At boot the firmware runs its self-test (a failure is logged and halts on
//! `udf`, as `panic-probe` does, so `probe-rs run` exits non-zero), then serves frame
//! sessions for as long as it runs: after `Finish` the next `Setup` starts
//! a new one.
use crate::{log_reply, serve_frames, stack, Brain, LinkDown};
use controller::frame::{Frame, Link};
use panic_probe as _;
use rtt_target::{rtt_init, set_defmt_channel, ChannelMode, DownChannel, UpChannel};

/// Bytes of the log's up channel: a few lines of defmt frames, dropped (not blocking) when no probe reads.
const LOG_BYTES: usize = 1024;

/// The frame channels: requests down, replies up.
struct Rtt {
    requests: DownChannel,
    replies: UpChannel,
}

impl Link for Rtt {
    type Error = LinkDown;

    /// Waits for all of `buf`: RTT has no end of stream, the host is just slow or absent.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, LinkDown> {
        let mut done = 0;
        while let Some(rest) = buf.get_mut(done..).filter(|rest| !rest.is_empty()) {
            done += self.requests.read(rest);
        }
        Ok(done)
    }

    fn write(&mut self, buf: &[u8]) -> Result<(), LinkDown> {
        // BlockIfFull: returns once every byte is in the channel's buffer.
        if self.replies.write(buf) == buf.len() {
            Ok(())
        } else {
            Err(LinkDown)
        }
    }

    fn replied(&mut self, reply: &Frame) {
        log_reply(reply);
    }
}

/// The firmware on a board: sets up RTT, paints the stack, runs
/// `self_test` (the build's [`crate::self_test`] or [`crate::self_test_nodes`]; [`halt`]s if it fails), then serves frames over
/// RTT forever. The brain is borrowed, not moved (see `serve` for QEMU).
pub fn serve<B: Brain>(brain: &mut B, self_test: impl FnOnce(&mut B) -> Result<u32, u32>) -> ! {
    let channels = rtt_init! {
        up: {
            0: { size: LOG_BYTES, mode: ChannelMode::NoBlockSkip, name: "defmt" }
            1: { size: 64, mode: ChannelMode::BlockIfFull, name: "frames" }
        }
        down: {
            0: { size: 64, name: "frames" }
        }
    };
    set_defmt_channel(channels.up.0);
    stack::paint();
    defmt::info!("peristalsis firmware {} on RTT, {} table rows", B::BUILD, B::CAPACITY);
    match self_test(brain) {
        Ok(steps) => defmt::info!("self-test passed: {} steps", steps),
        Err(step) => {
            defmt::error!("self-test FAILED at step {}", step);
            halt()
        }
    }
    let mut link = Rtt { requests: channels.down.0, replies: channels.up.1 };
    loop {
        if serve_frames(brain, &mut link).is_err() {
            defmt::error!("a reply could not be written to RTT up channel 1");
            halt()
        }
        defmt::info!("waiting for the next Setup");
    }
}

/// Stops on a permanently undefined instruction: a HardFault, which `probe-rs run` reports and
/// exits non-zero on (what `panic-probe` ends with), with no panic path linked.
fn halt() -> ! {
    cortex_m::asm::udf()
}
