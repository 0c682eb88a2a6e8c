"""The pycairo and llvmpipe (moderngl, EGL) peer rows of ``workbench compare``.

Each peer runs on a tiny block through the runner and through the adapter
API; skipped (with the reason) where pycairo, moderngl or an EGL llvmpipe
context is unavailable here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.experiment.adapters import ADAPTERS, exact_triangle_mask
from workbench.experiment.runner import run_experiment
from workbench.experiment.spec import parse_experiment
from workbench.registry import get_registry

PEERS = [("line", "random_segments", "pycairo.stroke"), ("line", "random_segments", "llvmpipe.lines"),
         ("polyfill", "random_triangles", "pycairo.fill"), ("polyfill", "random_stars", "pycairo.fill"),
         ("polyfill", "random_triangles", "llvmpipe.triangles")]


def _need(stage: str, name: str):
    peer = ADAPTERS[stage].peers[name]
    if not peer.available:
        pytest.skip(f"{name}: {peer.unavailable_reason}")
    return peer


@pytest.mark.parametrize("stage, workload, name", PEERS, ids=[f"{s}-{w}-{p}" for s, w, p in PEERS])
def test_peer_through_adapter(stage, workload, name):
    peer = _need(stage, name)
    ad = ADAPTERS[stage]
    assert name in ad.available_peers(workload)
    params = {"mean_length": 30.0} if stage == "line" else {}
    inputs = ad.make(workload, 12, params, 0)
    out = peer.run(peer.prepare(inputs))
    fb = peer.image(out, inputs)
    side = inputs["canvas"] if stage == "line" else inputs["height"]
    assert fb.shape == (side, side, 3) and fb.dtype == np.uint8
    assert fb.any()                                          # it drew something
    err, _ = ad.score(peer.impl(), inputs, 5)
    assert ad.primary(err) >= 0


@pytest.mark.parametrize("stage, name", [("line", "pycairo.stroke"), ("polyfill", "pycairo.fill"),
                                         ("line", "llvmpipe.lines"), ("polyfill", "llvmpipe.triangles")])
def test_peer_image_is_in_our_row_order(stage, name):
    """A primitive near the bottom (small y) shows in the low rows of the image (row 0 at the bottom)."""
    from workbench.stages.line import Segments
    from workbench.stages.polyfill import Polygons

    peer = _need(stage, name)
    if stage == "line":
        inputs = {"segments": Segments.from_array([[2, 3, 40, 3]]), "canvas": 64, "seed": 0}
    else:
        inputs = {"polygons": Polygons.from_triangles([[[2.0, 1.0], [40.0, 1.0], [20.0, 9.0]]]),
                  "width": 64, "height": 64, "seed": 0}
    fb = peer.image(peer.run(peer.prepare(inputs)), inputs)
    rows = np.flatnonzero(fb.any(axis=(1, 2)))
    assert rows.size and rows.max() < 12, rows


def test_exact_triangle_mask_matches_exact_scorer():
    from workbench.exact.polyfill import exact_mask
    from workbench.workloads import random_triangles

    polys = random_triangles(4, 64, radius=8.0, seed=5)
    fixed = polys.snapped().reshape(-1, 3, 2)
    for k in range(4):
        ref = exact_mask(polys, k, 64, 64)
        assert (exact_triangle_mask(fixed[k], (0, 0, 64, 64)) == ref).all()


def test_llvmpipe_triangle_census_is_recorded():
    """The census of pixels differing from the exact rule is in the error dict; llvmpipe's
    rule is the half-open rule (0 pixels differ, also with many centres on edges)."""
    from workbench.stages.polyfill import Polygons

    peer = _need("polyfill", "llvmpipe.triangles")
    ad = ADAPTERS["polyfill"]
    inputs = ad.make("random_triangles", 50, {}, 0)
    err, _ = ad.score(peer.impl(), inputs, 5)
    assert err["census_triangles"] == 50 and err["pixels_covered_exact_census"] > 0
    assert err["pixels_differing_from_exact"] == err["pixels_peer_only"] + err["pixels_exact_only"] == 0
    rng = np.random.default_rng(1)
    v = rng.integers(10, 54, (40, 1, 2)) + rng.integers(-8, 9, (40, 3, 2)) + 0.5  # vertices on centres
    ties = {"polygons": Polygons.from_triangles(v.astype(float)), "width": 64, "height": 64}
    assert peer.impl().extra_error(ties)["pixels_differing_from_exact"] == 0


def test_peers_in_a_compare_run(tmp_path):
    wanted = [n for s, _, n in PEERS if ADAPTERS[s].peers[n].available]
    if not wanted:
        pytest.skip("neither pycairo nor llvmpipe is available")
    exp = parse_experiment({"repeats": 2, "warmup": 0, "studies": [
        {"stage": "polyfill", "variants": ["scanline@numba"], "peers": ["pycairo.fill", "llvmpipe.triangles"],
         "error_limit": 3, "workloads": [{"name": "random_triangles", "sizes": [20]}]},
        {"stage": "line", "variants": ["bresenham@numba"], "peers": ["pycairo.stroke", "llvmpipe.lines"],
         "error_limit": 5, "workloads": [{"name": "random_segments", "sizes": [20],
                                          "params": {"mean_length": 20}}]}]}, get_registry())
    data = run_experiment(exp, tmp_path, quiet=True, echo=None)
    rows = {rid: r for b in data["blocks"].values() for rid, r in b["rows"].items()}
    for name in set(wanted):
        r = rows[name]
        assert r["kind"] == "peer" and r["status"] == "ok", r
        assert len(r["times_s"]) == 2 and r["image"] and (tmp_path / r["image"]).is_file()
    if "llvmpipe.triangles" in wanted:
        assert rows["llvmpipe.triangles"]["error"]["pixels_differing_from_exact"] == 0
    json.loads((tmp_path / "results.json").read_text())


def test_unavailable_peer_is_skipped_with_reason(monkeypatch):
    ad = ADAPTERS["polyfill"]
    peer = ad.peers["llvmpipe.triangles"]
    monkeypatch.setattr(peer, "reason", lambda: "no EGL here")
    assert "llvmpipe.triangles" not in ad.available_peers("random_triangles")
    listed = {u["id"]: u["reason"] for u in ad.unavailable_peers("random_triangles")}
    assert listed["llvmpipe.triangles"] in ("no EGL here", "module moderngl is not installed")


def test_empty_batches():
    from workbench.stages.line import Segments
    from workbench.stages.polyfill import Polygons

    cases = [("line", n, {"segments": Segments.from_array(np.zeros((0, 4), int)), "canvas": 32, "seed": 0})
             for n in ("pycairo.stroke", "llvmpipe.lines")]
    cases += [("polyfill", n, {"polygons": Polygons.from_triangles(np.zeros((0, 3, 2))), "width": 32,
                               "height": 32, "seed": 0}) for n in ("pycairo.fill", "llvmpipe.triangles")]
    for stage, name, inputs in cases:
        peer = ADAPTERS[stage].peers[name]
        if not peer.available:
            continue
        fb = peer.image(peer.run(peer.prepare(inputs)), inputs)
        assert fb.shape == (32, 32, 3) and not fb.any(), name
        err, _ = ADAPTERS[stage].score(peer.impl(), inputs, 5)
        assert ADAPTERS[stage].primary(err) == 0, (name, err)
