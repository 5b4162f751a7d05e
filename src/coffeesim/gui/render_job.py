"""File → Render video's child process: :func:`coffeesim.render.render_run` with its progress
on stdout and a cancel read from stdin, so the window's own VTK view and the offscreen render
never share a thread (or a crash).

    python -m coffeesim.gui.render_job '{"run_dir": ..., "output": ..., "first": 0, "last": 9,
                                          "size": [1280, 720], "camera": ..., "view": ...}'

Lines it prints: ``progress DONE TOTAL`` after each frame, then one of ``done ["path", ...]``
(exit 0), ``cancelled`` (exit 130), ``error MESSAGE`` (exit 2 for bad input or a failed write,
1 for anything else). A line ``cancel`` on stdin, or stdin closing (the window went away),
stops the render at the next frame: the render's temporary file is removed and an earlier file
of the same name is kept. This module does not import Qt.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import traceback
from pathlib import Path


class RenderCancelled(Exception):
    """Raised through render_run's progress callback to stop it."""


def _watch(stream, cancel: threading.Event) -> None:
    for line in stream:
        if line.strip() == "cancel":
            break
    cancel.set()  # "cancel", or the window closed its end


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # leave through the finally blocks
    try:
        job = json.loads(args[0])
    except (IndexError, ValueError) as exc:
        print(f"error the render job needs its settings as JSON ({exc})", flush=True)
        return 2
    cancel = threading.Event()
    threading.Thread(target=_watch, args=(sys.stdin, cancel), daemon=True).start()

    from ..render import RenderError, render_run
    from ..runfolder import OutputError

    def progress(done: int, total: int) -> None:
        print(f"progress {done} {total}", flush=True)
        if cancel.is_set() and done < total:
            raise RenderCancelled

    try:
        if cancel.is_set():
            raise RenderCancelled
        fps = job.get("fps")
        written = render_run(
            job["run_dir"],
            job["output"],
            frames=range(int(job["first"]), int(job["last"]) + 1),
            size=tuple(job.get("size", (1280, 720))),
            camera=job.get("camera", "three-quarter"),
            view=job.get("view", "particles"),
            fps=None if fps is None else float(fps),
            progress=progress,
        )
    except RenderCancelled:
        print("cancelled", flush=True)
        return 130
    except (RenderError, OutputError) as exc:
        print(f"error {exc}", flush=True)
        return 2
    except Exception as exc:  # a readable line for the window, the details on stderr
        traceback.print_exc()
        where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        at = f" (at {Path(where.filename).name}:{where.lineno})" if where else ""
        print(f"error {type(exc).__name__}: {exc}{at}", flush=True)
        return 1
    print("done " + json.dumps([str(p) for p in written]), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
