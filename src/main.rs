//! The `fieldsim` binary: everything is in the library's [`fieldsim::cli`]. Exit status:
//! 0 success, 1 a run failed, 2 bad input (usage, scenario files, unknown names).
#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    fieldsim::cli::main(std::env::args_os())
}
