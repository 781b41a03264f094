//! The `occ3d-studio` command line.

fn main() -> std::process::ExitCode {
    // Piped into `head`, exit quietly on a closed pipe as Unix tools do, instead of panicking in
    // println! (Rust ignores SIGPIPE by default).
    // SAFETY: setting a signal disposition to the default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    occ3d_studio::cli::run()
}
