//! AFL++ target: [`effector_fuzz::codec`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::codec(data));
}
