//! `twin`: see [`twin::cli`].

fn main() -> std::process::ExitCode {
    twin::cli::main()
}
