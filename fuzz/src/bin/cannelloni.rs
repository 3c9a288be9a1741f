//! AFL++ target: [`effector_fuzz::cannelloni`].

fn main() {
    afl::fuzz!(|data: &[u8]| effector_fuzz::cannelloni(data));
}
