"""``workbench render``: a 3D scene file to a PNG (or an animated GIF).

    workbench render SCENE.toml -o out.png [--use STAGE=VARIANT ...] [--size WxH]
                     [--frames N] [--fps F] [--explain] [--timings]

With ``--frames N`` (N > 1) the scene's animation runs for N frames and
the output is an animated GIF (the output name must end in ``.gif``).
Bad scene files print one line naming the key and the problem, exit 2.
"""

from __future__ import annotations

import time

from ..errors import InputError


def parse_size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    try:
        size = (int(w), int(h))
    except ValueError:
        size = None
    if not sep or size is None or size[0] <= 0 or size[1] <= 0 or size[0] * size[1] > 2 ** 26:
        raise InputError("--size", f"expected WIDTHxHEIGHT with positive sides and at most 2**26 pixels, got {text!r}")
    return size


def cmd_render(args) -> int:
    from ..cli import _parse_use
    from ..image import save_gif, save_png
    from ..scene3d.loader import load_scene
    from .pipeline import Renderer
    from .plan import explain

    scene = load_scene(args.scene)
    size = parse_size(args.size) if args.size else None
    if args.frames is None:
        args.frames = scene.animation.frames if scene.animation is not None and str(args.output).lower().endswith(
            ".gif") else 1
    if args.frames < 1:
        raise InputError("--frames", f"must be >= 1, got {args.frames}")
    out = str(args.output)
    if args.frames > 1 and not out.lower().endswith(".gif"):
        raise InputError("--output", f"{args.frames} frames are written as an animated GIF: name it *.gif, got {out}")
    if args.frames == 1 and out.lower().endswith(".gif"):
        pass  # a one-frame GIF is fine
    r = Renderer(scene, _parse_use(args.use), size, linear=False)  # only the 8-bit image is written
    if args.explain:
        print(explain(r.plan))
    t = time.perf_counter()
    frames = []
    from tqdm import tqdm

    for k in tqdm(range(args.frames), desc="rendering", unit="frame", disable=args.frames < 4 or args.quiet):
        f = r.render(k)
        frames.append(f)
        if args.timings:
            print(f"frame {k}: " + ", ".join(f"{name} {sec * 1e3:.2f} ms" for name, sec in f.timings.items()))
    dt = time.perf_counter() - t
    if args.frames > 1 or out.lower().endswith(".gif"):
        path = save_gif([f.image for f in frames], out, fps=args.fps)
    else:
        path = save_png(frames[0].image, out)
    print(f"wrote {path} ({r.plan.width}x{r.plan.height}, {args.frames} frame(s)) in {dt:.3f} s")
    return 0


def add_parser(sub) -> None:
    pr = sub.add_parser("render", help="render a 3D scene file to PNG (or an animated GIF)",
                        description="Render a 3D scene (TOML; see docs/scenes3d.md) through the pipeline of "
                                    "swappable stages: vertex, tri_clip, raster, interp, hsr, shade.")
    pr.add_argument("scene", help="the scene file (.toml)")
    pr.add_argument("-o", "--output", required=True, help="the PNG (or, with --frames, GIF) to write")
    pr.add_argument("--use", action="append", metavar="STAGE=ALGORITHM[@BACKEND]",
                    help="choose a variant for a stage, e.g. --use shade=phong --use hsr=depth_sort (repeatable)")
    pr.add_argument("--size", metavar="WxH", help="frame-buffer size (default: the scene's viewport)")
    pr.add_argument("--frames", type=int, default=None,
                    help="render N frames of the scene's animation (GIF output); default 1, or the scene's "
                         "[animation] frames when the output is a .gif")
    pr.add_argument("--fps", type=float, default=10.0, help="GIF frame rate (default 10)")
    pr.add_argument("--explain", action="store_true",
                    help="print the resolved chain of stages and what it allocates")
    pr.add_argument("--timings", action="store_true", help="print the time of each step per frame")
    pr.add_argument("--quiet", action="store_true", help="no progress bar")
    pr.set_defaults(func=cmd_render)
