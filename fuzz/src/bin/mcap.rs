//! AFL++ target: [`effector_fuzz::mcap`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::mcap(data));
}
