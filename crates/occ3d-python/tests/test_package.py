"""What ships with the package: type stubs, py.typed, docstrings that make help() useful."""
import importlib.resources
import pydoc

import occ3d


def test_the_package_ships_its_stubs_and_marker():
    files = {p.name for p in importlib.resources.files("occ3d").iterdir()}
    assert {"py.typed", "_occ3d.pyi", "__init__.py"} <= files


def test_help_is_useful_for_every_entry_point():
    for name in ("load", "save", "Metric", "RayIoU", "rayiou", "cast_rays", "lidar_visibility",
                 "camera_visibility", "keyframe_cameras", "render", "generate", "check"):
        doc = getattr(occ3d, name).__doc__
        assert doc and len(doc) > 150, name
    text = pydoc.render_doc(occ3d.Metric)
    assert "add_batch" in text and "count_miou" in text and "official" in text


def test_the_version_is_the_crates():
    assert occ3d.__version__ == "0.1.0"
