"""The foil beside what an artist uses instead, as pictures: the meshes one benchmark case saved
(foil, Geometry Nodes' Points to Volume -> Volume to Mesh, Shrinkwrap), rendered by Workbench from
one camera in one light, with their triangles, pieces and handles; the second row cuts each mesh
through the middle, which shows the volume mesh's inner shell, its tunnels and bubbles
(tests/bench/test_side_by_side.py).

    .venv/bin/python bench/run.py            # the default run saves the meshes of bunny-20000-clean
    .venv/bin/python bench/side_by_side.py   # -> docs/images/foil_vs_geometry_nodes.png
    .venv/bin/python bench/side_by_side.py --runs OUT/runs --case bunny-2000-clean --out /tmp/s.png

It needs the ``bpy`` module (the project's .venv has it). Colours tell the pieces apart: the
largest grey, the second amber, every other one red (the title says so when they are big enough
to see: the 20k bunny's 14 small pieces are single voxels' bubbles).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
for _path in (str(HERE), str(ROOT)):  # bench/ (metrics.py) and the repository (demo_scenes)
    if _path not in sys.path:
        sys.path.insert(0, _path)

import metrics  # noqa: E402  (bench/metrics.py: the benchmark's own figures)

DEFAULT_RUNS = HERE / "results" / "default" / "runs"
DEFAULT_OUT = ROOT / "docs" / "images" / "foil_vs_geometry_nodes.png"
DEFAULT_CASE = "bunny-20000-clean"
METHODS = (("foil", "Foil"),
           ("gn_volume", "Points to Volume -> Volume to Mesh"),
           ("shrinkwrap", "Shrinkwrap (Nearest Vertex)"))
VIEW = (-120.0, 15.0)  # azimuth, elevation in degrees (Blender's z up): the bunny's face and flank
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # the models are y up
MIN_VISIBLE = 0.01     # share of faces in a mesh's smaller pieces before the title names colours
CUT_TURN = 45.0        # degrees the cut plane turns (about z) from facing the camera: the ears
                       # stay, and one sees the inside at an angle (the volume's perforated wall)
PIECE_RGBA = ((0.62, 0.70, 0.80, 1.0), (0.95, 0.65, 0.20, 1.0), (0.85, 0.10, 0.10, 1.0))


class MissingMeshes(SystemExit):
    """The benchmark has not saved this case's meshes: the message says which and what to run."""


def mesh_paths(runs: Path, case: str) -> dict[str, Path]:
    """``runs/<case>--<method>.mesh.npz`` of every method, as bench/worker.py names them."""
    paths = {m: Path(runs) / f"{case}--{m}.mesh.npz" for m, _ in METHODS}
    missing = [p.name for p in paths.values() if not p.is_file()]
    if missing:
        raise MissingMeshes(
            f"side_by_side: no saved mesh {', '.join(missing)} in {runs}. Run the benchmark first: "
            "'.venv/bin/python bench/run.py' saves bunny-20000-clean's meshes there; for another "
            "case run e.g. 'bench/run.py --tiers 2k --clouds bunny --methods "
            "foil,gn_volume,shrinkwrap --no-scaling --out OUT' and pass --runs OUT/runs.")
    return paths


def load(path: Path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(path) as data:
        return (np.asarray(data["vertices"], np.float64).reshape(-1, 3) @ Y_UP_TO_Z_UP.T,
                np.asarray(data["faces"], np.int64).reshape(-1, 3))


def key_figures(F: np.ndarray) -> dict:
    """Triangles, pieces and handles as the benchmark counts them (bench/metrics.py): pieces are
    connected components, handles the genus summed over the closed ones."""
    topology = metrics.core_function("edge_topology")(F)
    parts = metrics.closed_parts(F)
    return {"triangles": int(len(F)), "pieces": int(topology.components),
            "handles": int(parts["closed_genus"]),
            "open_pieces": int(topology.components) - parts["closed_components"]}


def caption(label: str, figures: dict) -> str:
    def count(n, word):
        return f"{n:,} {word}{'' if n == 1 else 's'}"

    line = (f"{count(figures['triangles'], 'triangle')}, {count(figures['pieces'], 'piece')}, "
            f"{count(figures['handles'], 'handle')}")
    if figures["open_pieces"]:
        line += f" ({figures['open_pieces']:,} open)"
    return f"{label}\n{line}"


def piece_rank(F: np.ndarray) -> np.ndarray:
    """Per face: 0 on the piece with the most faces, 1 on the second, 2 on every other one."""
    face_piece = metrics.vertex_pieces(F)[F[:, 0]]
    sizes = np.bincount(face_piece)
    rank = np.empty(len(sizes), np.int64)
    rank[np.argsort(-sizes, kind="stable")] = np.arange(len(sizes))
    return np.minimum(rank[face_piece], len(PIECE_RGBA) - 1)


def behind_cut(V: np.ndarray, F: np.ndarray, centre, towards_camera, turn=CUT_TURN) -> np.ndarray:
    """Per face: whether its centroid lies behind the plane through ``centre`` whose normal is
    ``towards_camera`` turned by ``turn`` degrees about z: what a cut through the middle keeps."""
    a = np.radians(turn)
    normal = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]
                      ) @ np.asarray(towards_camera, np.float64)
    return (V[F].mean(axis=1) - centre) @ normal <= 0.0


def _mesh_object(bpy, name: str, V, F, rank, materials):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(V))
    mesh.vertices.foreach_set("co", np.ascontiguousarray(V, np.float32).ravel())
    mesh.loops.add(3 * len(F))
    mesh.loops.foreach_set("vertex_index", np.ascontiguousarray(F, np.int32).ravel())
    mesh.polygons.add(len(F))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(F), 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(F), 3, np.int32))
    mesh.polygons.foreach_set("material_index", np.ascontiguousarray(rank, np.int32))
    mesh.update()
    mesh.validate()
    for material in materials:
        mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _scene(bpy, resolution: int):
    """An empty scene with Workbench, the demo's studio light and white background."""
    bpy.ops.wm.read_homefile(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = "BLENDER_WORKBENCH"
    sc.render.resolution_x = sc.render.resolution_y = resolution
    sc.render.resolution_percentage = 100
    sc.view_settings.view_transform = "Standard"
    world = bpy.data.worlds.new("side_by_side_white")
    world.color = (1.0, 1.0, 1.0)
    sc.world = world
    shading = sc.display.shading
    shading.light, shading.color_type = "STUDIO", "MATERIAL"
    shading.show_specular_highlight = True
    shading.show_cavity, shading.cavity_type = True, "BOTH"
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    sc.collection.objects.link(camera)
    sc.camera = camera
    return sc, camera


def render_all(meshes: dict, folder: Path, resolution: int, view=VIEW, cut: bool = True) -> list:
    """Render every (V, F) of ``meshes`` alone from one camera; ``cut`` adds each one cut open.
    Returns [(png, method, is_cut)]."""
    import bpy
    from mathutils import Vector

    from demo_scenes._common import _material, _place_camera, _render

    sc, camera = _scene(bpy, resolution)
    every = np.concatenate([V for V, _ in meshes.values()])
    centre = 0.5 * (every.min(axis=0) + every.max(axis=0))
    radius = float(np.linalg.norm(every - centre, axis=1).max())
    _place_camera(camera, centre, radius, view, 1.0)
    towards_camera = np.asarray(camera.location - Vector(centre))
    materials = [_material(f"side_by_side_piece_{i}", rgba) for i, rgba in enumerate(PIECE_RGBA)]
    shots = []
    for method, (V, F) in meshes.items():
        rank = piece_rank(F)
        variants = [("whole", F, rank)]
        if cut:
            keep = behind_cut(V, F, centre, towards_camera)
            variants.append(("cut", F[keep], rank[keep]))
        for variant, faces, ranks in variants:
            obj = _mesh_object(bpy, f"{method}_{variant}", V, faces, ranks, materials)
            png = folder / f"{method}_{variant}.png"
            _render(sc, png, None)
            bpy.data.objects.remove(obj)
            shots.append((png, method, variant == "cut"))
    return shots


def compose(case: str, runs: Path, out: Path, resolution: int = 480, cut: bool = True) -> Path:
    """The picture of ``case``: one column per method, the whole mesh above, cut open below."""
    from demo_scenes._common import write_contact_sheet

    paths = mesh_paths(runs, case)
    meshes = {m: load(p) for m, p in paths.items()}
    labels = dict(METHODS)
    captions = {m: caption(labels[m], key_figures(F)) for m, (_, F) in meshes.items()}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="side_by_side_") as tmp:
        shots = render_all(meshes, Path(tmp), resolution, cut=cut)
        images = ([(png, captions[m]) for png, m, is_cut in shots if not is_cut]
                  + [(png, f"{labels[m]}, cut open") for png, m, is_cut in shots if is_cut])
        title = f"{case}; below: cut through the middle"
        if any(np.mean(piece_rank(F) > 0) >= MIN_VISIBLE for _, F in meshes.values()):
            title += "; pieces by size: grey, amber, red"
        if write_contact_sheet(images, out, title) is None:
            raise SystemExit("side_by_side: matplotlib is missing: run with the project's .venv")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=DEFAULT_CASE, help=f"benchmark case (default {DEFAULT_CASE})")
    ap.add_argument("--runs", type=Path, default=DEFAULT_RUNS,
                    help="a bench/run.py results folder's runs/ (default: the default run's)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the PNG to write")
    ap.add_argument("--resolution", type=int, default=480, help="pixels of each square render")
    ap.add_argument("--no-cut", action="store_true", help="leave out the row of cut-open meshes")
    args = ap.parse_args(argv)
    mesh_paths(args.runs, args.case)  # first: the missing meshes are the likelier news
    try:
        import bpy  # noqa: F401
    except ImportError:
        raise SystemExit("side_by_side: needs the bpy module: run it with the project's .venv")
    out = compose(args.case, args.runs, args.out, args.resolution, cut=not args.no_cut)
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
