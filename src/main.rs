//! The `occ3d-studio` command line.

fn main() -> std::process::ExitCode {
    occ3d_studio::cli::run()
}
