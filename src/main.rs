//! The `occ3d-studio` command line, and with no command the inspector on the bundled sample.

mod cli;

fn main() -> std::process::ExitCode {
    // Piped into `head`, exit quietly on a closed pipe as Unix tools do, instead of panicking in
    // println! (Rust ignores SIGPIPE by default).
    // SAFETY: setting a signal disposition to the default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cli::run()
}
