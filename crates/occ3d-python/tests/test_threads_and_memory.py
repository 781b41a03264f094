"""The package releases the GIL while it computes, two threads compute correctly at once, and
10,000 calls leave the memory where it was."""
import threading
import time

import numpy as np

import occ3d
from conftest import SAMPLE, OfficialMetric, synthetic_frames


def rss_kb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def test_two_threads_compute_at_once_and_both_are_right():
    frames = [synthetic_frames(3, seed=s) for s in (11, 12)]
    results = [None, None]
    errors = []

    def work(i):
        try:
            m = occ3d.Metric(use_image_mask=True)
            for _ in range(5):
                for gt, pred, lidar, camera in frames[i]:
                    m.add_batch(pred, gt, lidar, camera)
            r = occ3d.RayIoU()
            for gt, pred, _, _ in frames[i]:
                r.add_batch(pred, gt)
            results[i] = (m.confusion_matrix, r.result())
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for i in (0, 1):
        official = OfficialMetric(use_image_mask=True)
        for _ in range(5):
            for gt, pred, lidar, camera in frames[i]:
                official.add_batch(pred, gt, lidar.astype(bool), camera.astype(bool))
        np.testing.assert_array_equal(results[i][0], official.hist)
        alone = occ3d.RayIoU()
        for gt, pred, _, _ in frames[i]:
            alone.add_batch(pred, gt)
        assert results[i][1] == alone.result()


def test_the_gil_is_released_while_rays_are_cast():
    gt, pred, _, _ = synthetic_frames(1, seed=13)[0]
    origins = np.tile([[0.98, 0.0, 1.84]], (8, 1)) + np.arange(8)[:, None] * [1.0, 0.5, 0.0]
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.perf_counter()
    for _ in range(3):
        occ3d.cast_rays(gt, pred, origins)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # With the GIL held the counter would not run at all during the calls.
    assert len(during) > (end - start) / 0.01, (len(during), end - start)


def test_ten_thousand_calls_do_not_grow_memory():
    label = occ3d.load(SAMPLE)
    small = np.full((20, 20, 4), 17, np.uint8)
    small[3, 3, 1] = 4
    grid = occ3d.Grid((0.0, 0.0, 0.0, 8.0, 8.0, 1.6), (0.4, 0.4, 0.4))
    points = np.array([[1.0, 1.0, 0.5], [5.0, 2.0, 0.3]])
    origins = np.array([[4.0, 4.0, 1.0]] * 2)

    def calls(n):
        for _ in range(n):
            m = occ3d.Metric(use_image_mask=True)
            m.add_batch(label.semantics, label.semantics, label.mask_lidar, label.mask_camera)
            m.confusion_matrix
            occ3d.lidar_visibility(small, points, origins, grid=grid)
            try:
                m.add_batch(small, label.semantics, None, None)
            except ValueError:
                pass

    calls(500)
    before = rss_kb()
    calls(10_000)
    grown = rss_kb() - before
    assert grown < 20_000, f"resident memory grew by {grown} kB over 10,000 calls"
