"""Pictures of the built-in cups and machines for the Coffee tab's galleries, rendered offscreen
by the renderer's own :class:`~coffeesim.render.SceneView` in the materials runs are drawn in
(ceramic cups, the clear glass, brushed-steel machines), and kept on disk so that the window
opens without rendering anything.

A thumbnail is a PNG in the cache folder (:func:`cache_dir`) named by its model and a key
(:func:`thumbnail_key`) made of the model's geometry source, its material's look, the size and
:data:`VERSION`: a change to any of these makes new files, an old file is never shown for a
changed model. The window renders missing ones in a child process
(``python -m coffeesim.gui.thumbnails DIR cup:mug machine:drip ...``), so it never waits for
VTK; each file is written under a temporary name and renamed when complete.

This module does not import Qt (the child process does not need it).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import signal
import sys
from pathlib import Path

VERSION = 1
"""Bumped when the way thumbnails are drawn changes (camera, light, background)."""

SIZE = (96, 72)
"""Thumbnail width and height in pixels (rendered at twice this, then halved: smoother)."""

CACHE_ENV = "COFFEESIM_CACHE_DIR"
"""Environment variable naming the cache folder (tests point it at a temporary one)."""

KINDS = ("cup", "machine")


def cache_dir() -> Path:
    """Where thumbnails are kept: $COFFEESIM_CACHE_DIR/thumbnails, else the user's cache folder
    ($XDG_CACHE_HOME or ~/.cache on Linux, ~/Library/Caches on macOS, %LOCALAPPDATA% on
    Windows) / coffeesim / thumbnails."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env) / "thumbnails"
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "coffeesim" / "thumbnails"


def builtin_models(kind: str) -> tuple[str, ...]:
    """The built-in model names of a kind ("cup" or "machine"); cheap (no geometry built)."""
    if kind == "cup":
        from ..geometry.cups import CUP_NAMES

        return CUP_NAMES
    if kind == "machine":
        from ..geometry.machines import MACHINE_NAMES

        return MACHINE_NAMES
    raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")


def material_of(kind: str, name: str) -> str:
    """The material a run draws the built-in model in (as ``sim.world`` chooses for "auto")."""
    if kind == "machine":
        return "metal"
    return "glass" if name == "glass" else "ceramic"


@functools.cache
def _source_digest() -> str:
    """What the built-in geometry and the looks are made from: the two geometry modules'
    source and the material table's text."""
    import importlib.util

    h = hashlib.sha256()
    for module in ("coffeesim.geometry.cups", "coffeesim.geometry.machines"):
        spec = importlib.util.find_spec(module)
        h.update(Path(spec.origin).read_bytes())
    h.update(_looks_text().encode())
    return h.hexdigest()


def _looks_text() -> str:
    """The LOOKS table of render/scene_view.py as text, read from its source file (importing
    the module would load VTK, which the window's start should not wait for)."""
    import importlib.util

    spec = importlib.util.find_spec("coffeesim.render.scene_view")
    text = Path(spec.origin).read_text(encoding="utf-8")
    start = text.find("LOOKS")
    end = text.find("}  # fmt: skip", start)
    return text[start:end] if start >= 0 and end > start else text


def thumbnail_key(kind: str, name: str) -> str:
    """A short hash of everything the picture depends on."""
    h = hashlib.sha256(
        f"{VERSION}|{SIZE}|{kind}|{name}|{material_of(kind, name)}|{_source_digest()}".encode()
    )
    return h.hexdigest()[:16]


def thumbnail_path(kind: str, name: str, folder: Path | None = None) -> Path:
    """The file a thumbnail is (or will be) kept in."""
    folder = cache_dir() if folder is None else Path(folder)
    return folder / f"{kind}-{name}-{thumbnail_key(kind, name)}.png"


def missing(folder: Path | None = None) -> list[tuple[str, str]]:
    """The (kind, name) of built-in models with no thumbnail on disk yet."""
    return [
        (kind, name)
        for kind in KINDS
        for name in builtin_models(kind)
        if not thumbnail_path(kind, name, folder).is_file()
    ]


def _objects(kind: str, name: str):
    """The model as the renderer's SceneObject, standing on y = 0."""
    import numpy as np

    from ..geometry.solids import SceneObject

    if kind == "cup":
        from ..geometry.cups import builtin_cup

        mesh = builtin_cup(name).mesh
    else:
        from ..geometry.machines import builtin_machine

        mesh = builtin_machine(name).mesh
    return [
        SceneObject(
            kind,
            name,
            material_of(kind, name),
            np.asarray(mesh.vertices, dtype=np.float64),
            np.asarray(mesh.faces, dtype=np.int64),
        )
    ]


def render_thumbnail(kind: str, name: str, path: Path, view=None) -> Path:
    """Render one built-in model to path (PNG, SIZE pixels), written under a temporary name
    and renamed when complete. view: a SceneView of twice SIZE to reuse (default a new one)."""
    import imageio.v2 as imageio
    import numpy as np

    from ..render.scene_view import SceneView

    own = view is None
    if own:
        view = SceneView(size=(2 * SIZE[0], 2 * SIZE[1]))
    try:
        view.show_objects(_objects(kind, name), 0.002)
        view.frame_scene()
        view.set_camera("three-quarter")
        cam = view.plotter.camera
        cam.zoom(1.3 if kind == "cup" else 1.15)
        view.plotter.reset_camera_clipping_range()
        img = view.image().astype(np.float32)
        # Halve by averaging 2 × 2 blocks: smoother edges than rendering at the small size.
        h, w = img.shape[0] // 2 * 2, img.shape[1] // 2 * 2
        small = img[:h, :w].reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3))
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
        try:
            imageio.imwrite(tmp, np.round(small).astype(np.uint8), format="PNG")
            os.replace(tmp, path)
        finally:
            with contextlib.suppress(OSError):
                tmp.unlink()
    finally:
        if own:
            view.close()
    return path


def render_all(items, folder: Path | None = None, report=print) -> None:
    """Render the thumbnails of items ((kind, name) pairs) into folder, one view for all;
    report(line) after each: ``done KIND NAME PATH``."""
    from ..render.scene_view import SceneView

    view = SceneView(size=(2 * SIZE[0], 2 * SIZE[1]))
    try:
        for kind, name in items:
            path = render_thumbnail(kind, name, thumbnail_path(kind, name, folder), view)
            report(f"done {kind} {name} {path}")
    finally:
        view.close()


def main(argv: list[str] | None = None) -> int:
    """``python -m coffeesim.gui.thumbnails DIR [KIND:NAME ...]`` (default: every missing one
    in DIR, or the user's cache folder when DIR is "-")."""
    args = sys.argv[1:] if argv is None else argv
    # The window stops this process with SIGTERM: leave through Python, so that a file being
    # written is removed (the finally above), not left half-written.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    folder = None if not args or args[0] == "-" else Path(args[0])
    items = [tuple(a.split(":", 1)) for a in args[1:]] or missing(folder)
    for kind, name in items:
        if kind not in KINDS or name not in builtin_models(kind):
            print(f"error unknown model {kind}:{name}", flush=True)
            return 2

    def report(line: str) -> None:
        print(line, flush=True)

    render_all(items, folder, report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
