"""The command line: list, draw, demo; clear errors, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from workbench.cli import main
from workbench.image import load_png

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_json(capsys):
    code, out, _ = run(capsys, "list", "--json")
    assert code == 0
    rows = json.loads(out)
    assert rows, "no variants listed"
    for row in rows:
        assert {"id", "stage", "algorithm", "backend", "available", "reason"} <= set(row)
        assert row["id"] == f"{row['stage']}/{row['algorithm']}@{row['backend']}"
    assert {"line", "clip", "polyfill", "region_fill", "triangulate", "line_aa"} <= {r["stage"] for r in rows}


def test_list_one_stage(capsys):
    code, out, _ = run(capsys, "list", "--stage", "clip")
    assert code == 0 and "clip/" in out and "line/" not in out
    code, _, err = run(capsys, "list", "--stage", "nope")
    assert code == 2 and "known stages" in err


@pytest.mark.parametrize("command", [[], ["list"], ["draw"], ["demo"], ["report"], ["check-plugin"], ["compare"]])
def test_help(command):
    out = subprocess.run([sys.executable, "-m", "workbench.cli", *command, "--help"],
                         capture_output=True, text=True)
    assert out.returncode == 0 and "usage: workbench" in out.stdout


def test_console_script_runs():
    exe = Path(sys.executable).parent / "workbench"
    if not exe.exists():
        pytest.skip("console script not installed next to this interpreter")
    out = subprocess.run([str(exe), "list"], capture_output=True, text=True)
    assert out.returncode == 0 and "line/bresenham@reference" in out.stdout


@pytest.mark.parametrize("scene", EXAMPLES, ids=lambda p: p.stem)
def test_draw_examples(capsys, tmp_path, scene):
    out = tmp_path / "out.png"
    code, stdout, err = run(capsys, "draw", str(scene), "-o", str(out), "--explain")
    assert code == 0, err
    assert "->" in stdout and "no depth buffer" in stdout
    img = load_png(out)
    assert img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) >= 2


def test_stars_fill_rules(capsys, tmp_path):
    out = tmp_path / "stars.png"
    assert run(capsys, "draw", str(ROOT / "examples/stars.toml"), "-o", str(out))[0] == 0
    img = load_png(out)
    bg, blue = (250, 250, 245), (30, 90, 200)
    assert tuple(img[384, 128]) == bg      # pentagram core, odd-even: outside
    assert tuple(img[384, 384]) == blue    # pentagram core, nonzero: inside


def test_maze_fill_stays_inside_walls(capsys, tmp_path):
    out = tmp_path / "maze.png"
    assert run(capsys, "draw", str(ROOT / "examples/maze.toml"), "-o", str(out))[0] == 0
    img = load_png(out)
    green = (img == np.array([120, 200, 120])).all(axis=-1)
    white = (img == 255).all(axis=-1)
    black = (img == 0).all(axis=-1)
    inside = np.zeros_like(green)
    inside[1:400, 1:400] = True
    # A perfect maze is connected: every corridor pixel inside the border is filled.
    assert green.sum() > 0.5 * inside.sum()
    assert not (white & inside).any()
    assert black.sum() > 0


@pytest.mark.parametrize("variant", ["line=dda@reference", "line=bresenham@numba", "polyfill=scanline",
                                     "clip=cohen_sutherland", "region_fill=span@numba"])
def test_draw_with_use(capsys, tmp_path, variant):
    scene = ROOT / "examples/maze.toml" if not variant.startswith("polyfill") else ROOT / "examples/gasket.toml"
    code, _, err = run(capsys, "draw", str(scene), "-o", str(tmp_path / "x.png"), "--use", variant)
    assert code == 0, err


@pytest.mark.parametrize("argv, message", [
    (["--use", "line=nope"], "unknown algorithm 'nope' for stage 'line'"),
    (["--use", "line=bresenham@gpu"], "known variants of stage 'line'"),
    (["--use", "linefoo"], "expected STAGE=ALGORITHM"),
    (["--use", "triangulate=ear_clipping"], "does not use stage"),
    (["--use", "nosuchstage=x"], "known stages"),
])
def test_draw_bad_use(capsys, tmp_path, argv, message):
    code, _, err = run(capsys, "draw", str(ROOT / "examples/maze.toml"), "-o", str(tmp_path / "x.png"), *argv)
    assert code == 2 and message in err and "Traceback" not in err


BAD_SCENES = [
    ("", "canvas: missing table"),
    ("[canvas]\nwidth = 10\n", "canvas.height: missing"),
    ("[canvas]\nwidth = 0\nheight = 10\n", "canvas.width: must lie in [1, 32768]"),
    ("[canvas]\nwidth = 10\nheight = 10\nbackground = [1, 2]\n", "canvas.background"),
    ("[canvas]\nwidth = 10\nheight = 10\ncolour = 1\n", "canvas.colour: unknown key"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'blob'\n", "items[0].type"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'fill'\nseed = [10, 0]\n", "items[0].seed: pixel [10, 0] is outside"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'polygon'\ncontours = [[[0, 0], [1, 'a']]]\n", "items[0].contours[0][1]"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'polygon'\ncontours = [[[0, 0], [1, 1], [0, 1]]]\nrule = 'winding'\n", "items[0].rule"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'polygon'\ncontours = [[[0, 0], [1, 1], [0, 1e400]]]\n", "items[0].contours[0][2]"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'polygon'\ncontours = [[[0, 0], [1, 1], [0, 1e300]]]\n", "fixed-point range"),
    ("[canvas]\nwidth = 10\nheight = 10\n[clip]\nwindow = [5, 0, 1, 10]\n", "clip.window: inverted"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'lines'\n", "items[0]: give exactly one of"),
    ("[canvas]\nwidth = 10\nheight = 10\n[[items]]\ntype = 'gasket'\nvertices = [[0, 0], [1, 1], [0, 1]]\ndepth = 11\n", "items[0].depth"),
    ("[canvas\n", "not valid TOML"),
]


@pytest.mark.parametrize("text, message", BAD_SCENES, ids=[m for _, m in BAD_SCENES])
def test_bad_scene_errors(capsys, tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code, _, err = run(capsys, "draw", str(path), "-o", str(tmp_path / "x.png"))
    assert code == 2, err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_missing_scene_file(capsys, tmp_path):
    code, _, err = run(capsys, "draw", str(tmp_path / "none.toml"), "-o", str(tmp_path / "x.png"))
    assert code == 2 and "cannot read" in err


def test_demo(capsys, tmp_path):
    code, out, err = run(capsys, "demo", "--out", str(tmp_path / "demo"), "--examples", str(ROOT / "examples"), "--quiet")
    assert code == 0, err
    index = (tmp_path / "demo" / "index.md").read_text()
    pngs = sorted((tmp_path / "demo").glob("*.png"))
    assert len(pngs) >= 3 * 2
    for p in pngs:
        assert f"]({p.name})" in index
    # Exact variants of one stage draw identical pictures: every polygon-fill
    # and region-fill alternative differs from the default in 0 pixels.
    rows = [r.split("|") for r in index.splitlines() if r.startswith("| ")]
    exact = [r for r in rows if r[2].strip().startswith(("polyfill/", "region_fill/"))]
    assert exact, "no fill alternatives drawn"
    for r in exact:
        assert r[4].strip() == "0", r
