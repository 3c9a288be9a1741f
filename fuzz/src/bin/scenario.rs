//! AFL++ target: [`effector_fuzz::scenario`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::scenario(data));
}
