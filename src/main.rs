//! The `physv2a` command line. Thin: argument parsing lives in `cli`, computation in the library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
