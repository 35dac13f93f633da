fn main() -> std::process::ExitCode {
    coach_host::cli::main()
}
