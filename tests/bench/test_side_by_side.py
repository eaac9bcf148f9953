"""bench/side_by_side.py: the benchmark's saved meshes rendered and composed into one picture, here
on tiny synthetic meshes saved as the benchmark saves them."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

import side_by_side  # noqa: E402

from foil_testkit.testshapes import icosphere, together, torus_mesh  # noqa: E402

CASE = "tiny-12-clean"


def _save(folder, method, V, F):
    np.savez(folder / f"{CASE}--{method}.mesh.npz", vertices=V, faces=F)


@pytest.fixture
def runs(tmp_path):
    sphere = icosphere(2)
    bubble = (0.3 * icosphere(1)[0], icosphere(1)[1])
    torus = torus_mesh(major=0.6, minor=0.2, n_major=16, n_minor=8)
    _save(tmp_path, "foil", *sphere)
    _save(tmp_path, "gn_volume", *together(sphere, bubble, torus))  # 3 pieces, 1 handle
    _save(tmp_path, "shrinkwrap", *icosphere(1))
    return tmp_path


def test_missing_meshes_say_which_and_what_to_run(tmp_path):
    _save(tmp_path, "foil", *icosphere(1))
    with pytest.raises(side_by_side.MissingMeshes) as err:
        side_by_side.mesh_paths(tmp_path, CASE)
    message = str(err.value)
    assert f"{CASE}--gn_volume.mesh.npz" in message and f"{CASE}--shrinkwrap.mesh.npz" in message
    assert "--foil" not in message and "bench/run.py" in message


def test_key_figures_count_pieces_and_handles(runs):
    _, F = side_by_side.load(runs / f"{CASE}--gn_volume.mesh.npz")
    assert side_by_side.key_figures(F) == {"triangles": len(F), "pieces": 3, "handles": 1,
                                           "open_pieces": 0}
    ranks = side_by_side.piece_rank(F)
    assert np.bincount(ranks).tolist() == [320, 256, 80]      # sphere, torus, bubble: by size


def test_composition_is_three_columns_whole_and_cut(runs, tmp_path):
    pytest.importorskip("bpy")
    Image = pytest.importorskip("PIL.Image")
    out = side_by_side.compose(CASE, runs, tmp_path / "side.png", resolution=48)
    with Image.open(out) as img:
        # write_contact_sheet: 3.2 inches a column at 100 dpi; two rows of square renders + title
        assert img.size == (3 * 320, 2 * 320 + 50)
        assert img.mode == "P"                      # quantized: the README's picture stays small
        pixels = np.asarray(img.convert("L"))
    for middle in (0.31, 0.79):                     # across both rows of renders: meshes, not white
        assert (pixels[int(middle * len(pixels))] < 200).mean() > 0.3
