//! AFL++ target: [`effector_fuzz::candump`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::candump(data));
}
