//! The `househelper` binary: a thin shell over `househelper_cli`.

fn main() -> std::process::ExitCode {
    househelper_cli::main()
}
