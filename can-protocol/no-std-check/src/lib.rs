#![no_std]
//! Firmware-shaped use of the protocol crate: decode a command, answer with a status.

use can_protocol::messages::{Messages, ServoStatus, ServoStatusState};
use can_protocol::{CanFrame, decode, encode};

/// Decodes a received frame and, for a servo command, builds the status reply into `out`.
#[unsafe(no_mangle)]
pub extern "C" fn effector_servo_reply(id: u16, data: &[u8; 8], out: &mut [u8; 8]) -> bool {
    let Some(frame) = CanFrame::standard(id, data) else { return false };
    let Ok(decoded) = decode(&frame) else { return false };
    let Messages::ServoCommand(cmd) = decoded.message else { return false };
    let Ok(status) = ServoStatus::new(cmd.target_stroke_mm(), 0.0, 0.0, false, false, false, false, false, false, 0, ServoStatusState::Enabled, 0) else {
        return false;
    };
    match encode::<CanFrame>(&Messages::ServoStatus(status), decoded.counter) {
        Ok(reply) => {
            out.copy_from_slice(reply.data8());
            true
        }
        Err(_) => false,
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
