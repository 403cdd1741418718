//! The `prrcal` binary: the headless CLI (and, with no arguments, the TUI).

fn main() -> std::process::ExitCode {
    prrcal::cli::main()
}
