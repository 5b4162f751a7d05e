"""How fast the window is: from launch to the window on screen with its preview drawn, and from
a click on Simulate to the first frame drawn in the 3D view, for the default scene (or a scene
file). Optionally saves a picture of the window mid-run.

    xvfb-run -a -s "-screen 0 1920x1080x24" python benchmarks/gui_window.py \
        [scene.toml] [--screenshot docs/gui_mid_pour.png --at 0.6] [--camera three-quarter]

Needs a display (an X server such as Xvfb). Prints the figures; asserts nothing. The run goes
to a temporary folder and is cancelled after the picture (or after the first frame).
"""

from __future__ import annotations

import time

LAUNCHED = time.perf_counter()

import argparse  # noqa: E402
import tempfile  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", help="scene file (default: the built-in scene)")
    parser.add_argument("--screenshot", help="save the window mid-run as this PNG")
    parser.add_argument(
        "--at", type=float, default=0.6, help="simulated time [s] of the screenshot"
    )
    parser.add_argument("--camera", default="three-quarter", help="camera preset of the view")
    args = parser.parse_args()

    from PySide6.QtWidgets import QApplication

    app = QApplication([])
    from coffeesim.gui.app import MainWindow

    imported = time.perf_counter()
    window = MainWindow(args.scene, session_dir=tempfile.mkdtemp(prefix="coffeesim-bench-"))
    window.show()
    for _ in range(3):
        app.processEvents()
    shown = time.perf_counter()
    print(
        f"window open: {shown - LAUNCHED:.2f} s after launch (imports {imported - LAUNCHED:.2f} s, "
        f"window with its preview {shown - imported:.2f} s)"
    )
    view = window.viewport
    view.camera.setCurrentIndex(view.camera.findData(args.camera))

    window.simulate_button.click()
    clicked = window.simulate_clicked_at
    while window.running and view.first_frame_at is None:
        app.processEvents()
        time.sleep(0.002)
    if view.first_frame_at is None:
        print(f"no frame: {window.status_text.text()}")
        return
    print(f"Simulate to the first frame on screen: {view.first_frame_at - clicked:.2f} s")

    if args.screenshot:
        while window.running and (view.cache is None or _latest_time(view) < args.at):
            app.processEvents()
            time.sleep(0.01)
        for _ in range(3):
            app.processEvents()
        window.grab().save(args.screenshot)
        print(f"saved {args.screenshot} at {window.status_text.text()}")
    window.cancel()
    while window.running:
        app.processEvents()
        time.sleep(0.01)
    window.editor.mark_saved()
    window.close()


def _latest_time(view) -> float:
    if view.shown_index < 0:
        return -1.0
    return view.shown_index / max(view.cache.fps, 1.0)


if __name__ == "__main__":
    main()
