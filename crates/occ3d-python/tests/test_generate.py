"""occ3d.generate writes the command line's files, tells its events, and occ3d.check returns
the report of `check`."""
import filecmp
import os

import occ3d
from conftest import SYNTH, studio


def files(root):
    out = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            out[os.path.relpath(p, root)] = open(p, "rb").read()
    return out


def test_generate_writes_the_command_lines_files_and_tells_its_progress(tmp_path):
    studio("generate", SYNTH, "--out", tmp_path / "cli", "--threads", "2")
    events = []
    summary = occ3d.generate(SYNTH, tmp_path / "py", threads=1, progress=events.append)
    ours, cli = files(tmp_path / "py"), files(tmp_path / "cli")
    assert sorted(ours) == sorted(cli)
    for name in cli:
        assert ours[name] == cli[name], name
    assert summary["totals"]["keyframes_written"] == 4
    assert summary["merged"]["keyframes"] == 4 and summary["failures"] == []
    kinds = [e["event"] for e in events]
    assert kinds[0] == "reading" and kinds.count("keyframe") == 4
    assert events[-1] == {**events[-1], "event": "scene", "status": "generated", "keyframes": 4}
    # Run again: the scene's inputs are unchanged, so it is kept.
    again = occ3d.generate(SYNTH, tmp_path / "py", progress=False)
    assert again["totals"]["scenes_skipped"] == 1


def test_a_config_dict_changes_the_labels_and_check_reports_them(tmp_path, capsys):
    summary = occ3d.generate(SYNTH, tmp_path / "coarse", config={"refine": {"enabled": False}},
                             progress=True)
    assert summary["config"]["refine"]["enabled"] is False
    assert "keyframes" in capsys.readouterr().err, "a progress bar on standard error"
    report = occ3d.check(tmp_path / "coarse")
    rows = report["rows"]
    assert len(rows) == 4 and all(r["truth_miou"] is not None for r in rows)
    assert {"consistency_miou", "label_free", "temporal_with_previous"} <= set(rows[0])
    assert report["truth"] is not None
