//! Files we write load in numpy with the same keys, dtypes, shapes and values, and files numpy
//! writes (compressed or not, bool masks, int64 predictions, Fortran order) load here or fail
//! clearly. Runs numpy from the test environment (`common::python`).

use occ3d_core::Flavour;
use occ3d_core::io::labels::load_prediction;
use occ3d_core::io::{load_label, save_label};

use crate::common::{random_label, run_python, temp_dir};

#[test]
fn numpy_reads_what_we_write() {
    let dir = temp_dir("np-read");
    let mut label = random_label(42);
    let mut go = occ3d_core::Dense3::filled(label.grid.dims, 0u16);
    go.set([7, 8, 9], 513);
    label.go_instances = Some(go);
    let path = dir.path().join("labels.npz");
    save_label(&path, &label).unwrap();
    let script = r#"
import sys, numpy as np
d = np.load(sys.argv[1])
for k in sorted(d.files):
    a = d[k]
    print(k, a.dtype, a.shape, int(a.astype(np.int64).sum()), int((a.astype(np.int64) * np.arange(a.size).reshape(a.shape) % 1000003).sum()), a.flags['C_CONTIGUOUS'])
"#;
    let out = run_python([
        std::ffi::OsStr::new("-c"),
        script.as_ref(),
        path.as_os_str(),
    ]);
    let checksum = |v: &[u8]| -> (i64, i64) {
        let sum = v.iter().map(|&x| x as i64).sum();
        let weighted = v
            .iter()
            .enumerate()
            .map(|(i, &x)| x as i64 * i as i64 % 1_000_003)
            .sum();
        (sum, weighted)
    };
    let mut expected = String::new();
    let go_sum: i64 = 513;
    let go_w = 513 * (7 * 3200 + 8 * 16 + 9) as i64 % 1_000_003;
    expected.push_str(&format!(
        "go_instances uint16 (200, 200, 16) {go_sum} {go_w} True\n"
    ));
    for (k, a) in [
        ("mask_camera", &label.mask_camera),
        ("mask_lidar", &label.mask_lidar),
        ("semantics", &label.semantics),
    ] {
        let (s, w) = checksum(a.as_slice());
        expected.push_str(&format!("{k} uint8 (200, 200, 16) {s} {w} True\n"));
    }
    assert_eq!(out, expected);
}

#[test]
fn we_read_what_numpy_writes() {
    let dir = temp_dir("np-write");
    let script = r#"
import sys, os, numpy as np
out = sys.argv[1]
rng = np.random.default_rng(5)
sem = np.where(rng.random((200, 200, 16)) < 0.1, rng.integers(0, 17, (200, 200, 16)), 17).astype(np.uint8)
lidar = rng.random((200, 200, 16)) < 0.2
cam = lidar & (rng.random((200, 200, 16)) < 0.5)
np.savez_compressed(os.path.join(out, 'compressed.npz'), semantics=sem, mask_lidar=lidar.astype(np.uint8), mask_camera=cam.astype(np.uint8))
np.savez(os.path.join(out, 'stored_bool.npz'), semantics=sem, mask_lidar=lidar, mask_camera=cam)
np.savez_compressed(os.path.join(out, 'fortran.npz'), semantics=np.asfortranarray(sem), mask_lidar=lidar, mask_camera=cam)
np.savez_compressed(os.path.join(out, 'pred.npz'), pred=sem.astype(np.int64))
print(int(sem.sum()), int(lidar.sum()), int(cam.sum()))
"#;
    let out = run_python([
        std::ffi::OsStr::new("-c"),
        script.as_ref(),
        dir.path().as_os_str(),
    ]);
    let nums: Vec<u64> = out.split_whitespace().map(|s| s.parse().unwrap()).collect();
    for name in ["compressed.npz", "stored_bool.npz"] {
        let label = load_label(dir.path().join(name)).unwrap();
        let sum: u64 = label.semantics.as_slice().iter().map(|&v| v as u64).sum();
        assert_eq!(sum, nums[0], "{name}");
        assert_eq!(label.mask_lidar.count_nonzero() as u64, nums[1], "{name}");
        assert_eq!(label.mask_camera.count_nonzero() as u64, nums[2], "{name}");
    }
    let e = load_label(dir.path().join("fortran.npz"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Fortran order") && e.contains("fortran.npz"),
        "{e}"
    );
    let pred = load_prediction(
        dir.path().join("pred.npz"),
        Flavour::Nuscenes,
        [200, 200, 16],
    )
    .unwrap();
    let label = load_label(dir.path().join("compressed.npz")).unwrap();
    assert_eq!(pred, label.semantics);
}
