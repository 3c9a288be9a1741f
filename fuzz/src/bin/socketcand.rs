//! AFL++ target: [`effector_fuzz::socketcand`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::socketcand(data));
}
