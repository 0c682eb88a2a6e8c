"""`workbench render`: PNG and GIF output, --explain, --size, --use, and clear errors (exit 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from workbench.cli import main

EX = Path(__file__).parent.parent / "examples" / "3d"


def test_png_with_explain_and_use(tmp_path, capsys):
    out = tmp_path / "s.png"
    assert main(["render", str(EX / "sphere.toml"), "-o", str(out), "--size", "64x48", "--use", "shade=flat",
                 "--explain", "--timings"]) == 0
    text = capsys.readouterr().out
    assert "shade/flat@" in text and "allocates:" in text and "frame 0:" in text
    with Image.open(out) as im:
        assert im.size == (64, 48) and np.asarray(im).std() > 5


def test_spinning_cube_to_an_animated_gif(tmp_path):
    out = tmp_path / "cube.gif"
    assert main(["render", str(EX / "cube.toml"), "-o", str(out), "--frames", "4", "--size", "48x48",
                 "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 4
        frames = []
        for k in range(4):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    assert not np.array_equal(frames[0], frames[1])  # it spins


@pytest.mark.parametrize("args, words", [
    (["no-such.toml", "-o", "x.png"], "cannot read"),
    ([str(EX / "sphere.toml"), "-o", "x.png", "--use", "raster=nope"], "unknown algorithm"),
    ([str(EX / "sphere.toml"), "-o", "x.png", "--use", "nostage=x"], "unknown stage"),
    ([str(EX / "sphere.toml"), "-o", "x.png", "--size", "0x10"], "--size"),
    ([str(EX / "sphere.toml"), "-o", "x.png", "--frames", "3"], "GIF"),
    ([str(EX / "sphere.toml"), "-o", "x.png", "--frames", "0"], "--frames"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    assert main(["render"] + args) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_bad_scene_file_names_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[objects]]\nmesh = "sphere"\nradius = -1\n')
    assert main(["render", str(bad), "-o", str(tmp_path / "x.png")]) == 2
    assert "objects[0].radius" in capsys.readouterr().err
