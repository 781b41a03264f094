"""The label generation pipeline and its quality check from Python."""
from __future__ import annotations

import json
import os
import sys
from typing import Any, Callable, Optional, Sequence, Union

from . import _occ3d

Progress = Union[bool, Callable[[dict], None]]


class _Bar:
    """A text progress bar on standard error, one line per scene."""

    def __init__(self, stream: Any = None) -> None:
        self.stream = stream or sys.stderr
        self.total = {}

    def __call__(self, event: dict) -> None:
        kind = event["event"]
        if kind in ("warning", "note"):
            self.stream.write(f"\nwarning: {event.get('warning') or event.get('note')}\n")
        elif kind == "reading":
            self.stream.write(f"{event['scene']}: reading inputs\r")
        elif kind == "scene" and event["status"] == "started":
            self.total[event["scene"]] = event["keyframes"]
            self._draw(event["scene"], 0, event["keyframes"])
        elif kind == "keyframe":
            self._draw(event["scene"], event["done"], event["total"])
        elif kind == "scene":
            self.stream.write(f"\n{event['scene']}: {event['status']} in {event['seconds']:.1f} s\n")
        self.stream.flush()

    def _draw(self, scene: str, done: int, total: int) -> None:
        filled = 30 * done // max(total, 1)
        self.stream.write(f"\r{scene}: [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} keyframes")


def generate(dataroot: "os.PathLike[str] | str", out: "os.PathLike[str] | str",
             config: Union[None, dict, "os.PathLike[str]", str] = None,
             scenes: Optional[Sequence[str]] = None, threads: Optional[int] = None,
             progress: Progress = True, force: bool = False, shard: Optional[str] = None,
             version: Optional[str] = None) -> dict:
    """Generates Occ3D labels of a nuScenes-layout dataroot or Waymo segment(s) into the
    release root `out`, as `occ3d-studio generate` does: the same files, bit for bit, for any
    thread count.

    - `config`: None (the defaults), a dict of pipeline keys, or the path of a TOML or JSON
      file (`docs/PIPELINE.md` lists the keys).
    - `scenes`: names to generate (all by default); `threads`: worker threads (all cores by
      default); `shard`: `"I/N"` for one task of an array job (then run `merge`); `force`:
      regenerate scenes whose labels are current.
    - `progress`: True shows a progress bar on standard error, False nothing, and a callable
      receives each event as a dict (`event`: `reading`, `scene`, `keyframe`, `note`,
      `warning`, `shard`; the same objects as `generate --json`).

    Returns the run's summary as a dict (`totals`, `seconds`, `merged`, `failures`, `stats`,
    `config`). A keyframe that fails is listed in `failures`; the others are written.
    """
    if isinstance(config, dict):
        config_arg = ("<config dict>.json", json.dumps(config))
    elif config is not None:
        path = os.fspath(config)
        with open(path, encoding="utf-8") as f:
            config_arg = (path, f.read())
    else:
        config_arg = None
    if progress is True:
        callback: Optional[Callable[[dict], None]] = _Bar()
    elif progress is False or progress is None:
        callback = None
    elif callable(progress):
        callback = progress
    else:
        raise ValueError("progress must be True, False or a callable")
    on_event = None if callback is None else (lambda text: callback(json.loads(text)))
    if threads is not None and int(threads) < 1:
        raise ValueError("threads must be at least 1")
    summary = _occ3d.generate(os.fspath(dataroot), os.fspath(out), config=config_arg,
                              scenes=list(scenes or []), threads=None if threads is None else int(threads),
                              shard=shard, force=bool(force), version=version, on_event=on_event)
    return json.loads(summary)


def check(root: Union["os.PathLike[str]", str, Sequence[Any]],
          scene_root: Optional["os.PathLike[str] | str"] = None) -> dict:
    """The quality report of `occ3d-studio check` over one generated root (or a list of
    them): per keyframe (`rows`) the 3D-2D consistency mIoU, the label-free measures
    (held-out LiDAR agreement, dynamic trail rate), temporal consistency with the previous
    keyframe and, on synthetic scenes, the truth mIoU; per camera consistency; and each
    measure's rank correlation with the truth. Returns it as a dict."""
    roots = [os.fspath(root)] if isinstance(root, (str, os.PathLike)) else [os.fspath(r) for r in root]
    return json.loads(_occ3d.check(roots, None if scene_root is None else os.fspath(scene_root)))
