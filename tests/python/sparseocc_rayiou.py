"""RayIoU as SparseOcc computes it, ported to numpy from the definition (MCG-NJU/SparseOcc at
af4d9df: loaders/ego_pose_dataset.py for the origins, loaders/ray_metrics.py for the rays and
counts, lib/dvr/dvr.cu render_forward for the walk). Written for the tests, independently of the
studio's Rust code, as the reference the studio's RayIoU must reproduce ray for ray.

Usage: sparseocc_rayiou.py GT_ROOT PRED_DIR [OUT.npz]
  GT_ROOT holds gts/<scene>/<token>/labels.npz and, optionally, annotations.json (origins from
  the scene's keyframes, as EgoPoseDataset picks them; without it the fixed LIDAR_TOP origin);
  PRED_DIR holds <token>.npz with the prediction under 'semantics', 'pred' or 'arr_0'.
  OUT.npz gets, per frame in sorted token order: the origins, and for every ray of every origin
  the classes and float32 depths in both grids; and the dataset's counts tp, gt, pred.
  Prints the counts and each frame's origins as JSON.
"""
import glob
import json
import math
import os
import sys

import numpy as np

PC_RANGE = [-40, -40, -1.0, 40, 40, 5.4]
VOXEL_SIZE = 0.4
FREE = 17
NUM_CLASSES = 18
MAX_STEP = 1000
DBL_MAX = np.finfo(np.float64).max
LIDAR_TOP = [0.985793, 0.0, 1.84019]


def generate_lidar_rays():
    pitch_angles = [-(math.pi / 2 - math.atan(k + 1)) for k in range(10)]
    while pitch_angles[-1] < 0.21:
        pitch_angles.append(pitch_angles[-1] + (pitch_angles[-1] - pitch_angles[-2]))
    rays = []
    for pitch in pitch_angles:
        for az in np.arange(0, 360, 1):
            a = np.deg2rad(az)
            rays.append((np.cos(pitch) * np.cos(a), np.cos(pitch) * np.sin(a), np.sin(pitch)))
    return np.array(rays, dtype=np.float32)


def rotation_matrix(q):
    """pyquaternion's rotation_matrix of [w, x, y, z] (normalised first)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def trans_matrix(t, q):
    tm = np.eye(4)
    tm[:3, :3] = rotation_matrix(q)
    tm[:3, 3] = t
    return tm


def scene_origins(frames, ref_index):
    """EgoPoseDataset.__getitem__: frames are dicts with ego2global and lidar2ego poses."""
    def global_pose(f, inverse=False):
        pose = trans_matrix(*f["ego2global"]).dot(trans_matrix(*f["lidar2ego"]))
        return np.linalg.inv(pose) if inverse else pose

    ref = frames[ref_index]
    ref_lidar_from_global = global_pose(ref, inverse=True)
    ref_ego_from_lidar = trans_matrix(*ref["lidar2ego"])
    out = []
    for i, f in enumerate(frames):
        if i == ref_index:
            origin_tf = np.array([0.0, 0.0, 0.0], dtype=np.float32)
        else:
            ref_from_curr = ref_lidar_from_global.dot(global_pose(f))
            origin_tf = np.array(ref_from_curr[:3, 3], dtype=np.float32)
        pad = np.ones([4])
        pad[:3] = origin_tf
        origin = np.dot(ref_ego_from_lidar[:3], pad.T).T
        if np.abs(origin[0]) < 39 and np.abs(origin[1]) < 39:
            out.append((origin, f["token"]))
    if len(out) > 8:
        idx = np.round(np.linspace(0, len(out) - 1, 8)).astype(np.int64)
        out = [out[i] for i in idx]
    return out


def render_forward(occ, origin, points):
    """dvr.cu render_forward for one origin and many end points, all in float32 voxel units;
    occ is indexed [x, y, z]. Returns (distance in voxel units as float32, voxel x, y, z)."""
    nx, ny, nz = occ.shape
    xo = origin.astype(np.float64)
    xe = points.astype(np.float64)
    r = xe - xo[None, :]
    gt_d = np.sqrt(r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1] + r[:, 2] * r[:, 2])
    d = r / gt_d[:, None]
    n = len(points)
    v = np.tile(np.trunc(xo).astype(np.int64), (n, 1))
    step = np.where(d >= 0, 1, -1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        boundary = v + (step > 0)
        t_max = np.where(d != 0, (boundary - xo[None, :]) / d, DBL_MAX)
        t_delta = np.where(d != 0, step / d, DBL_MAX)
    dist = np.full(n, -1.0)
    hit_voxel = np.zeros((n, 3), dtype=np.int64)
    found = np.zeros(n, dtype=bool)
    was_inside = np.zeros(n, dtype=bool)
    last_d = np.zeros(n)
    last_v = np.zeros((n, 3), dtype=np.int64)
    active = np.ones(n, dtype=bool)
    rows = np.arange(n)
    for _ in range(MAX_STEP + 1):
        if not active.any():
            break
        inside = ((v[:, 0] >= 0) & (v[:, 0] < nx) & (v[:, 1] >= 0) & (v[:, 1] < ny)
                  & (v[:, 2] >= 0) & (v[:, 2] < nz))
        active &= ~(~inside & was_inside)
        # The axis stepped: x if tx < ty and tx < tz; else z if tx < ty; else y if ty < tz;
        # else z.
        tx, ty, tz = t_max[:, 0], t_max[:, 1], t_max[:, 2]
        axis = np.where(tx < ty, np.where(tx < tz, 0, 2), np.where(ty < tz, 1, 2))
        exit_d = t_max[rows, axis]
        here = v.copy()
        sel = active
        with np.errstate(over="ignore"):
            v[rows[sel], axis[sel]] += step[rows[sel], axis[sel]]
            t_max[rows[sel], axis[sel]] += t_delta[rows[sel], axis[sel]]
        rec = active & inside
        was_inside |= rec
        last_d[rec] = exit_d[rec]
        last_v[rec] = here[rec]
        occupied = np.zeros(n, dtype=bool)
        ii = rows[rec]
        occupied[ii] = occ[here[ii, 0], here[ii, 1], here[ii, 2]] > 0.5
        newly = rec & occupied & ~found
        dist[newly] = exit_d[newly]
        hit_voxel[newly] = here[newly]
        found |= newly
        # A ray found occupied stops reading further voxels, as the kernel's search breaks.
        active &= ~found
    miss = ~found & was_inside
    dist[miss] = last_d[miss]
    hit_voxel[miss] = last_v[miss]
    return dist.astype(np.float32), hit_voxel


def process_one_sample(sem, lidar_rays, origins):
    occ = (sem != FREE).astype(np.float32)
    offset = np.array(PC_RANGE[:3], dtype=np.float32)
    scaler = np.array([VOXEL_SIZE] * 3, dtype=np.float32)
    labels, depths = [], []
    for origin in origins:
        origin = np.asarray(origin, dtype=np.float64)
        endpts = lidar_rays.astype(np.float64) + origin[None, :]
        o = ((origin - offset.astype(np.float64)) / scaler.astype(np.float64)).astype(np.float32)
        e = ((endpts - offset.astype(np.float64)) / scaler.astype(np.float64)).astype(np.float32)
        dist, voxel = render_forward(occ, o, e)
        dist = dist * np.float32(VOXEL_SIZE)
        labels.append(sem[voxel[:, 0], voxel[:, 1], voxel[:, 2]])
        depths.append(dist)
    return np.concatenate(labels), np.concatenate(depths).astype(np.float32)


def calc_counts(pairs):
    thresholds = [1, 2, 4]
    gt_cnt = np.zeros(NUM_CLASSES, dtype=np.int64)
    pred_cnt = np.zeros(NUM_CLASSES, dtype=np.int64)
    tp_cnt = np.zeros((3, NUM_CLASSES), dtype=np.int64)
    for (pl, pd), (gl, gd) in pairs:
        keep = gl != FREE
        pl, pd, gl, gd = pl[keep], pd[keep], gl[keep], gd[keep]
        err = np.abs(pd - gd)
        for j, t in enumerate(thresholds):
            close = err < t
            for c in range(NUM_CLASSES):
                if j == 0:
                    gt_cnt[c] += (gl == c).sum()
                    pred_cnt[c] += (pl == c).sum()
                tp_cnt[j][c] += ((gl == c) & (pl == c) & close).sum()
    return tp_cnt, gt_cnt, pred_cnt


def load_pred(path):
    z = np.load(path)
    for key in ("semantics", "pred", "arr_0"):
        if key in z.files:
            return np.reshape(z[key], [200, 200, 16]).astype(np.uint8)
    raise KeyError(path)


def frames_and_origins(root):
    files = sorted(glob.glob(os.path.join(root, "gts", "*", "*", "labels.npz")),
                   key=lambda p: os.path.basename(os.path.dirname(p)))
    ann_path = os.path.join(root, "annotations.json")
    ann = json.load(open(ann_path)) if os.path.exists(ann_path) else None
    out = []
    for f in files:
        token = os.path.basename(os.path.dirname(f))
        scene = os.path.basename(os.path.dirname(os.path.dirname(f)))
        if ann is None:
            origins = [(np.array(LIDAR_TOP), "")]
        else:
            infos = ann["scene_infos"][scene]
            ordered = sorted(infos.items(), key=lambda kv: kv[1]["timestamp"])
            frames = []
            for tok, info in ordered:
                lidar = info.get("lidar_extrinsic",
                                 {"translation": LIDAR_TOP, "rotation": [1, 0, 0, 0]})
                frames.append({
                    "token": tok,
                    "ego2global": (info["ego_pose"]["translation"], info["ego_pose"]["rotation"]),
                    "lidar2ego": (lidar["translation"], lidar["rotation"]),
                })
            ref = [t for t, _ in ordered].index(token)
            origins = scene_origins(frames, ref)
        out.append((token, f, origins))
    return out


def main():
    root, pred_dir = sys.argv[1:3]
    rays = generate_lidar_rays()
    result = {}
    pairs = []
    for i, (token, gt_path, origins) in enumerate(frames_and_origins(root)):
        gt = np.load(gt_path)["semantics"].astype(np.uint8)
        pred = load_pred(os.path.join(pred_dir, token + ".npz"))
        positions = [o for o, _ in origins]
        g = process_one_sample(gt, rays, positions)
        p = process_one_sample(pred, rays, positions)
        pairs.append((p, g))
        result[f"f{i}_token"] = np.array(token)
        result[f"f{i}_origins"] = np.array(positions, dtype=np.float64)
        result[f"f{i}_origin_keyframes"] = np.array([k for _, k in origins])
        result[f"f{i}_gt_class"], result[f"f{i}_gt_depth"] = g
        result[f"f{i}_pred_class"], result[f"f{i}_pred_depth"] = p
    tp, gt_cnt, pred_cnt = calc_counts(pairs)
    result["tp"], result["gt"], result["pred"] = tp, gt_cnt, pred_cnt
    result["frames"] = np.array(len(pairs))
    if len(sys.argv) > 3:
        np.savez(sys.argv[3], **result)
    summary = {
        "tp": tp.tolist(), "gt": gt_cnt.tolist(), "pred": pred_cnt.tolist(),
        "frames": [
            {"token": str(result[f"f{i}_token"]),
             "origins": result[f"f{i}_origins"].tolist(),
             "keyframes": result[f"f{i}_origin_keyframes"].tolist()}
            for i in range(len(pairs))
        ],
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
