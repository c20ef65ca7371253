//! The `promptnav` binary; see `promptnav --help` and the library's `cli` module.

fn main() -> std::process::ExitCode {
    promptnav::cli::main()
}
