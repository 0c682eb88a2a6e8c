"""The studies (workbench study ...): they run, write their files, and show what they claim."""

from __future__ import annotations

import json

from workbench.cli import main


def test_shading_study_orders_flat_gouraud_phong(tmp_path):
    from workbench.studies import shading

    rows = {r["variant"].split("@")[0]: r for r in shading.run(tmp_path, size=64, depth=3, repeats=1)}
    assert rows["shade/flat"]["rmse"] > rows["shade/gouraud"]["rmse"] > rows["shade/phong"]["rmse"]
    assert rows["shade/phong"]["rmse"] < 1e-9  # exact vertex normals on a sphere: Phong is exact
    for name in ("shading.json", "shading.png", "shading.md"):
        assert (tmp_path / name).stat().st_size > 100


def test_hidden_surface_study_shows_depth_sort_failing_and_the_full_sort_repairing(tmp_path):
    from workbench.studies import hidden_surfaces

    rows = {r["variant"].split("@")[0]: r for r in hidden_surfaces.run(tmp_path, repeats=1)}
    assert rows["hsr/depth_sort"]["wrong_fraction"] > 0.02
    assert rows["hsr/depth_sort_full"]["wrong_pixels"] == 0 and rows["hsr/zbuffer"]["wrong_pixels"] == 0
    assert rows["hsr/depth_sort_full"]["pieces"] > rows["hsr/depth_sort_full"]["triangles"]  # it split
    data = json.loads((tmp_path / "hidden_surfaces.json").read_text())
    assert len(data["rows"]) == len(rows)


def test_study_cli(tmp_path, capsys):
    assert main(["study", "hidden-surfaces", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "hidden-surfaces" / "hidden_surfaces.md").exists()
    try:
        main(["study", "nope"])
    except SystemExit as exc:
        assert exc.code == 2
    assert "invalid choice" in capsys.readouterr().err
