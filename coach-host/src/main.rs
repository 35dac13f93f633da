//! The `coach` command. Its global allocator counts heap allocations, for `coach bench tick`
//! ([`coach_host::bench::alloc`]).

#[global_allocator]
static ALLOCATOR: coach_host::bench::alloc::CountingAllocator = coach_host::bench::alloc::CountingAllocator;

fn main() -> std::process::ExitCode {
    coach_host::cli::main()
}
