"""occ3d.render: shape, dtype and colours of the headless renderer's images."""
import numpy as np
import pytest

import occ3d
from conftest import SAMPLE, SYNTH, synth_tokens

# The palette of FORMATS.md: car and driveable surface.
CAR = (255, 158, 0)
DRIVEABLE = (0, 207, 191)


def one_car():
    sem = np.full((200, 200, 16), 17, np.uint8)
    sem[90:110, 90:110, 3:6] = 4
    ones = np.ones_like(sem)
    return occ3d.Label(sem, ones, ones, occ3d.OCC3D_NUSCENES)


def test_a_render_of_the_real_sample_is_an_rgb_image_with_its_classes():
    img = occ3d.render(occ3d.load(SAMPLE), size=(320, 200))
    assert img.shape == (200, 320, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)[::7]}
    assert len(colours) > 12, "class colours, shaded per face"
    # The road is the sample's largest class: some pixel is close to its colour.
    d = np.abs(img.reshape(-1, 3).astype(int) - DRIVEABLE).sum(axis=1)
    assert d.min() < 40


def test_a_birds_eye_view_of_one_car_shows_the_car_colour_on_white():
    img = occ3d.render(one_car(), view="bev", size=(200, 200), ego=False)
    flat = img.reshape(-1, 3).astype(int)
    white = (flat == 255).all(axis=1).mean()
    car = (np.abs(flat - CAR).sum(axis=1) < 60).mean()
    assert white > 0.8, "free space is not drawn"
    assert 0.005 < car < 0.1, f"the car covers {car:.3f} of the image"
    # Its pixels sit at the image centre.
    ys, xs = np.nonzero((np.abs(img.astype(int) - CAR).sum(axis=2) < 60))
    assert abs(ys.mean() - 100) < 10 and abs(xs.mean() - 100) < 10


def test_panels_are_three_images_wide_and_hidden_classes_vanish():
    label = one_car()
    panels = occ3d.render(label, layer="panels", size=(160, 120))
    assert panels.shape == (120, 480, 3)
    hidden = occ3d.render(label, view="bev", size=(100, 100), hide=["car"], ego=False)
    assert (hidden == 255).all()


def test_a_camera_view_takes_the_cameras_size_and_draws_over_the_image():
    token = synth_tokens()[0]
    camera = occ3d.keyframe_cameras(SYNTH, token)[0]
    label = occ3d.load(next((SYNTH / "truth").glob(f"*/{token}/labels.npz")))
    picture = np.zeros((camera["height"], camera["width"], 3), np.uint8)
    picture[..., 2] = 200
    img = occ3d.render(label, view=camera, image=picture, opacity=0.5)
    assert img.shape == (camera["height"], camera["width"], 3)
    assert (img[..., 2] > 0).all(), "the image shows through everywhere"


def test_bad_render_requests_raise_value_error():
    label = one_car()
    for kwargs in (dict(layer="depth"), dict(view="side"), dict(size=(0, 10)), dict(hide=["dragon"])):
        with pytest.raises(ValueError):
            occ3d.render(label, **kwargs)
    with pytest.raises(ValueError):
        occ3d.render(np.zeros((200, 200, 16)))
