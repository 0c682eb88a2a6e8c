"""The block worker: runs one block in its own process and streams events.

``python -m workbench.experiment.child`` reads one JSON request on stdin::

    {"block": {...block definition...}, "exclude": [row ids], "plugins": [module names],
     "sys_path": [...]}

and writes one JSON object per line on its original stdout (anything the
variants print goes to stderr instead, so it cannot corrupt the stream).
Events, in order:

``{"ev": "setup"}`` ... ``{"ev": "work", "work": {...}}``
    The block's input is being built / was built.
``{"ev": "begin", "row": ID, "phase": "first" | "warmup" | "repeat" | "score" | "image"}``
    A call of row ID starts: the parent's per-call time limit runs from here.
``{"ev": "load", "row": ID, "t": s}``
    Loading the implementation (its import, so eagerly compiled Numba
    signatures) or building a peer's own input.
``{"ev": "first", "row": ID, "t": s}``, ``{"ev": "time", "row": ID, "t": s}``
    The first call (lazy JIT compile / program build included) and each timed repeat.
``{"ev": "fail", "row": ID, "status": "failed" | "malformed", "message": text}``
    The row raised or returned a malformed result; it takes no further part.
``{"ev": "error", "row": ID, "error": {...}, "primary": x, "subsample": text}``
``{"ev": "image", "row": ID, "png": base64}``
``{"ev": "done"}``

Timing is paired and interleaved: after every row's first call, the rows
run ``warmup`` untimed rounds and then ``repeats`` timed rounds, each round
calling every row once in the block's order (A B C A B C ...), in one
process, Numba and OpenCV pinned to one thread.  Each timed call is
``time.perf_counter`` around the stage boundary call, garbage collection
off.  Because numba code cannot be interrupted, the parent enforces the
time limit by killing this process (see :mod:`workbench.experiment.runner`).
"""

from __future__ import annotations

import base64
import gc
import importlib
import io
import json
import os
import sys
import time
import traceback


class _Stream:
    """JSON lines on a private duplicate of the original stdout."""

    def __init__(self, fd: int):
        self.f = os.fdopen(fd, "w", buffering=1, encoding="utf-8")

    def send(self, **event) -> None:
        self.f.write(json.dumps(event) + "\n")
        self.f.flush()


def _message(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _png(fb) -> str:
    from PIL import Image

    from ..image import to_upright

    buf = io.BytesIO()
    Image.fromarray(to_upright(fb)).save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _pin_threads() -> None:
    try:
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba is a dependency
        pass
    try:
        import cv2

        cv2.setNumThreads(1)
    except Exception:
        pass


def registry_for(plugins) -> object:
    """The registry with the extra plugin modules registered (the normal one without)."""
    from ..registry import build_registry, get_registry

    if not plugins:
        return get_registry()
    return build_registry(extra_plugins=[importlib.import_module(m) for m in plugins])


def run_block(block: dict, exclude, plugins, out: _Stream) -> None:
    """Run one block, sending the events of the module docstring to ``out``."""
    from .adapters import adapter

    _pin_threads()
    reg = registry_for(plugins)
    ad = adapter(block["stage"])
    out.send(ev="setup")
    inputs = ad.make(block["workload"], block["size"], block.get("params") or {}, block["seed"])
    out.send(ev="work", work=ad.work(inputs))

    rows = []  # (id, call, check, scorer-impl, image-fn)
    for vid in block["variants"]:
        if vid in exclude:
            continue
        v = reg.get(vid)
        rows.append([vid, "variant", v])
    for pname in block.get("peers", ()):
        if pname in exclude:
            continue
        rows.append([pname, "peer", ad.peers[pname]])

    calls = {}
    results = {}
    alive = []
    for rid, kind, obj in rows:
        out.send(ev="begin", row=rid, phase="first")
        try:
            t = time.perf_counter()
            if kind == "variant":
                impl = obj.implementation()
                fn = (lambda impl=impl: ad.run(impl, inputs))
            else:
                prep = obj.prepare(inputs)
                fn = (lambda prep=prep, obj=obj: obj.run(prep))
            out.send(ev="load", row=rid, t=time.perf_counter() - t)
            t = time.perf_counter()
            res = fn()
            dt = time.perf_counter() - t
        except Exception as exc:
            out.send(ev="fail", row=rid, status="failed", message=_message(exc))
            continue
        if kind == "variant":
            try:
                ad.check(res, inputs)
            except Exception as exc:
                out.send(ev="fail", row=rid, status="malformed", message=_message(exc))
                continue
        out.send(ev="first", row=rid, t=dt)
        calls[rid] = fn
        results[rid] = res
        alive.append(rid)

    rounds = [("warmup", block["warmup"]), ("repeat", block["repeats"])]
    for phase, count in rounds:
        for _ in range(count):
            for rid in list(alive):
                out.send(ev="begin", row=rid, phase=phase)
                gc.collect()
                gc.disable()
                try:
                    t = time.perf_counter()
                    calls[rid]()
                    dt = time.perf_counter() - t
                except Exception as exc:
                    gc.enable()
                    out.send(ev="fail", row=rid, status="failed", message=_message(exc))
                    alive.remove(rid)
                    continue
                gc.enable()
                if phase == "repeat":
                    out.send(ev="time", row=rid, t=dt)

    byid = {r[0]: r for r in rows}
    if block.get("error_limit"):
        for rid in alive:
            _, kind, obj = byid[rid]
            impl = obj if kind == "variant" else (obj.impl() if obj.impl else None)
            if impl is None:
                continue
            out.send(ev="begin", row=rid, phase="score")
            try:
                err, what = ad.score(impl, inputs, int(block["error_limit"]))
                out.send(ev="error", row=rid, error=err, primary=float(ad.primary(err)), subsample=what)
            except Exception as exc:
                out.send(ev="fail", row=rid, status="failed", message="scoring: " + _message(exc))
    if block.get("image"):
        for rid in alive:
            _, kind, obj = byid[rid]
            out.send(ev="begin", row=rid, phase="image")
            try:
                fb = ad.image(results[rid], inputs) if kind == "variant" else (
                    obj.image(results[rid], inputs) if obj.image else None)
                if fb is not None:
                    out.send(ev="image", row=rid, png=_png(fb))
            except Exception as exc:  # an image is a bonus: never fail the row for it
                out.send(ev="image_failed", row=rid, message=_message(exc))
    out.send(ev="done")


def _watch_parent(interval: float = 1.0) -> None:
    """Exit when the parent process is gone (it was killed): a daemon thread,
    so an orphaned worker stuck in a GIL-free (``nogil``) kernel or a sleep
    does not run on forever."""
    import threading

    parent = os.getppid()

    def watch():
        while True:
            time.sleep(interval)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent-watchdog").start()


def main() -> int:
    """Entry point of the child process (see the module docstring)."""
    _watch_parent()
    proto = os.dup(1)
    os.dup2(2, 1)                       # stray prints go to stderr
    sys.stdout = sys.stderr
    out = _Stream(proto)
    req = json.loads(sys.stdin.read())
    for p in reversed(req.get("sys_path") or ()):
        if p not in sys.path:
            sys.path.insert(0, p)
    try:
        run_block(req["block"], set(req.get("exclude") or ()), req.get("plugins") or (), out)
    except KeyboardInterrupt:  # interrupted, not broken: the parent records nothing
        return 130
    except BaseException as exc:  # the whole block broke (e.g. the workload)
        out.send(ev="block_failed", message=_message(exc))
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a process
    sys.exit(main())
