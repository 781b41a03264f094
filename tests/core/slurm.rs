//! Sharded generation on a real scheduler: `tests/slurm/array-job.sh` starts a single-node
//! Slurm, runs `generate` as an array job of three tasks, merges and compares with a single run.
//! Skips, saying why, without Slurm or root; `OCC3D_REQUIRE_SLURM=1` (set by `.ci/run`, which
//! installs Slurm) makes a skip a failure.

use std::path::Path;

#[test]
fn a_slurm_array_job_of_three_tasks_and_a_merge_equal_a_single_run() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/array-job.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .arg(env!("CARGO_BIN_EXE_occ3d-studio"))
        .output()
        .expect("bash runs tests/slurm/array-job.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        assert!(
            std::env::var_os("OCC3D_REQUIRE_SLURM").is_none(),
            "OCC3D_REQUIRE_SLURM is set but the Slurm test skipped: {stdout}"
        );
        eprintln!("skipped: {}", stdout.trim());
        return;
    }
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("identical: 3 Slurm array tasks + merge"),
        "{stdout}"
    );
    for task in 0..3 {
        assert!(
            stdout.contains(&format!(
                "\"shard\":\"{task}/3\",\"source\":\"SLURM_ARRAY_TASK_ID\""
            )),
            "{stdout}"
        );
    }
}
