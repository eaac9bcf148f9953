"""What every demo scene shares: the wrap with a progress bar, the foil object, the renders, the
paper's two plots, the CSV, the checks and the one-line summary.

A scene script builds its cloud in Blender and calls ``run(DemoScene(...))``; this module does the
rest, through the add-on's own Python API (``foil_addon.api``): the simulation is stepped with
``FoilSimulation`` (so the progress bar sees every iteration and ``result.stats`` has one row per
iteration), and ``api.create_foil_object`` turns the result into the animated foil object, exactly
as the ``foil.wrap`` operator does. The add-on is registered from this repository's source tree
(``import foil_addon``, as tests/blender does), so the saved file carries the panel's settings.

Output, in one folder per scene (default ``out/demo/<scene>/``; ``--out DIR`` or the environment
variable ``FOIL_DEMO_OUT`` for the parent folder):

=========================  =====================================================================
``<scene>.blend``          the cloud, its red points, the animated foil (open it and press play)
``iteration_0000.png`` ..  Workbench renders at iteration 0 (the initial sphere), 10, 20, 40, 55
``final.png``              the converged foil, same camera; ``final_closeup.png``: closer, opaque
``contact_sheet.png``      the renders side by side with their iteration numbers
``max_displacement.png``   the paper's plots: maximal displacement per iteration, and
``mean_nn_distance.png``   mean nearest-neighbour distance between foil vertices per iteration
``diagnostics.csv``        ``result.stats``: one row per iteration
``summary.json``           the numbers of the summary line and the checks (read by run_all.py)
=========================  =====================================================================

Checks (exit status 1 if one fails): the foil is a closed, oriented 2-manifold in one piece
(``quality.edge_topology``) without self-intersections (``quality.self_intersections``); every
cloud point is enclosed (``quality.enclosure`` with a surface tolerance of ``SURFACE_TOL`` times the
cloud's bounding-box diagonal, the tolerance the benchmark uses); the run converged (the epsilon
test, not ``max_iterations``); and the shape keys play back the recorded iterations exactly.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import math
import os
import sys
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # the add-on from this source tree (not add-on code: allowed here)
    sys.path.insert(0, str(REPO))


def _ensure_dependencies() -> None:
    """In a real Blender, SciPy and Matplotlib are not bundled: borrow the project's .venv when its
    Python version matches Blender's (Blender 4.2-5.0 and the .venv are both Python 3.11)."""
    if all(importlib.util.find_spec(m) for m in ("scipy", "matplotlib")):
        return
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = REPO / ".venv" / "lib" / version / "site-packages"
    if site.is_dir() and str(site) not in sys.path:
        sys.path.append(str(site))  # after Blender's own modules: its numpy stays first
    if importlib.util.find_spec("scipy") is None:
        raise SystemExit(
            f"The Foil demo needs SciPy, which this Python ({sys.executable}) lacks and {site} does "
            "not provide. Run 'bash scripts/env.sh' first (it makes .venv), use Blender 4.2-5.0 "
            "(Python 3.11), or install the Foil extension (it bundles SciPy).")


_ensure_dependencies()

import numpy as np  # noqa: E402

from foil_addon.core import FoilParams, FoilSimulation, WrapResult
from foil_addon.core.geometry import quality

PAPER_ITERATIONS = (10, 20, 40, 55)   # the iterations the paper's figures show
SURFACE_TOL = 1e-3                    # enclosure tolerance, fraction of the bbox diagonal
PLAYBACK_ALL_UNTIL = 60               # every iteration up to here becomes a shape key ...
MAX_SHAPE_KEYS = 240                  # ... and at most this many keys in all (keeps .blend small)
ANIMATION_FRAMES = 240                # the contraction plays in about 10 s at 24 fps
PLAYBACK_TOL = 1e-5                   # evaluated shape vs recorded frame, fraction of the diagonal
FOIL_RGBA = (0.55, 0.72, 0.92, 0.45)  # translucent foil, so the points inside stay visible
WIRE_RGBA = (0.08, 0.09, 0.12, 1.0)
POINT_RGBA = (0.85, 0.03, 0.03, 1.0)  # red points, as in the paper
GUIDE_RGBA = (0.0, 0.0, 0.0, 1.0)     # the paper's black lines "to guide the eye"


@dataclass
class DemoScene:
    """One scene: how to build its cloud in Blender and how to wrap it."""

    name: str
    """Folder and file name (``paper_box``)."""
    title: str
    """One line for the summary table."""
    build: Callable
    """``build(context) -> object``: adds the cloud (a mesh or point cloud object) to the empty
    scene and returns it; may add guide lines (``guide_lines``) and hidden reference objects."""
    params: FoilParams = field(default_factory=FoilParams)
    view: tuple[float, float] = (-60.0, 25.0)
    """Camera direction from the centre: azimuth from +X towards +Y, elevation, in degrees."""
    wire: bool = True
    """Draw the foil's edges (a Wireframe modifier on a second object sharing the foil's mesh)."""
    point_radius: float | None = None
    """Radius of the red point markers as a fraction of the bbox diagonal; None: from the spacing."""


# -- arguments --------------------------------------------------------------------------------------
def _script_args(argv):
    """Options after ``--`` (``blender -b --python x.py -- --out DIR``), else the script's own."""
    if argv is not None:
        return list(argv)
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1:]
    return sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else []


def _resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution must look like 640x480, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"resolution {w}x{h} is out of range (16..8192)")
    return w, h


def default_out_root() -> Path:
    env = os.environ.get("FOIL_DEMO_OUT")
    return Path(env).resolve() if env else REPO / "out" / "demo"


def parse_args(scene: DemoScene, argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog=f"demo_scenes/{scene.name}.py",
        description=f"Foil demo scene '{scene.name}': {scene.title}. Builds the scene in Blender, "
                    "wraps its cloud, renders, plots and saves everything into one folder.")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"output folder (default: $FOIL_DEMO_OUT/{scene.name}, "
                             f"else out/demo/{scene.name} in the repository)")
    parser.add_argument("--resolution", type=_resolution,
                        default=os.environ.get("FOIL_DEMO_RESOLUTION", "640x480"),
                        help="render size WIDTHxHEIGHT (default 640x480, or $FOIL_DEMO_RESOLUTION)")
    args = parser.parse_args(_script_args(argv))
    if isinstance(args.resolution, str):
        args.resolution = _resolution(args.resolution)
    args.out = (args.out or default_out_root() / scene.name).resolve()
    return args


# -- progress ---------------------------------------------------------------------------------------
class ProgressBar:
    """A text bar on stderr: levels done plus, within a level, log(displacement) on its way to
    epsilon (never moves back). Redrawn in place on a terminal, a line every few seconds otherwise."""

    def __init__(self, label: str, levels: int, epsilon: float | None, max_iterations: int,
                 stream=None, width: int = 24):
        self.label, self.levels, self.epsilon = label, max(1, levels), epsilon
        self.max_iterations = max_iterations
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.width = width
        self.start = time.perf_counter()
        self._shown = 0.0
        self._fraction = 0.0
        self._level = -1
        self._first = None

    def _within(self, displacement: float, iteration: int) -> float:
        if self.epsilon is None or not self.epsilon > 0:
            return iteration / self.max_iterations
        if not (math.isfinite(displacement) and 0 < displacement < 1e100):
            return 0.0
        if self._first is None:
            self._first = displacement
        if self._first <= self.epsilon:
            return 1.0
        return min(1.0, max(0.0, math.log(self._first / displacement)
                            / math.log(self._first / self.epsilon)))

    def update(self, info) -> None:
        if info.level != self._level:
            self._level, self._first = info.level, None
        level = min(info.level, self.levels - 1)
        within = self._within(info.max_displacement, info.iteration)
        self._fraction = max(self._fraction, (level + within) / self.levels)
        if info.done:
            self._fraction = 1.0
        now = time.perf_counter()
        if info.done or now - self._shown >= (0.1 if self.tty else 5.0):
            self._shown = now
            self._draw(info, now - self.start)

    def _draw(self, info, elapsed: float) -> None:
        filled = int(round(self._fraction * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        text = (f"{self.label:<18} [{bar}] {100 * self._fraction:3.0f}%  level {info.level + 1}/"
                f"{self.levels}  iteration {info.iteration}  max move {info.max_displacement:.2e}  "
                f"{info.fixed_count} fixed  {elapsed:5.1f} s")
        if self.tty:
            self.stream.write("\r" + text + "\x1b[K")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def simulate(points, params: FoilParams, label: str) -> tuple[WrapResult, float]:
    """Run the wrap to the end with a progress bar; returns (result, seconds)."""
    started = time.perf_counter()
    sim = FoilSimulation(points, params)
    plan = getattr(sim, "plan", None)
    levels = getattr(plan, "subdivisions", 0) + 1
    epsilon = None
    try:  # the epsilon the finest level must meet, in cloud units
        epsilon = float(sim.resolved.epsilon) * float(sim.cloud.scale)
    except AttributeError:
        pass
    bar = ProgressBar(label, levels, epsilon, params.max_iterations)
    try:
        for info in sim.steps():
            bar.update(info)
    finally:
        bar.close()
    result = sim.result()
    return result, time.perf_counter() - started


def recording_params(params: FoilParams) -> FoilParams:
    """``params`` recording every iteration (the plots and CSV are per iteration, and the paper's
    iterations 10, 20, 40, 55 must be frames); the simulation itself is unchanged by this."""
    return params.replace(record_every=1,
                          max_frames=max(params.max_frames, params.max_iterations + 64))


def playback_selection(result: WrapResult) -> np.ndarray:
    """Indices of the recorded frames that become shape keys: every frame up to
    ``PLAYBACK_ALL_UNTIL``, both frames around each subdivision, the last, and evenly spaced
    others up to ``MAX_SHAPE_KEYS`` in all."""
    iterations = np.asarray(result.stats["iteration"])
    keep = iterations <= PLAYBACK_ALL_UNTIL
    keep[[0, -1]] = True
    levels = np.asarray(result.stats.get("level", np.zeros_like(iterations)))
    change = np.flatnonzero(np.diff(levels) != 0)
    keep[change] = keep[change + 1] = True
    rest = np.flatnonzero(~keep)
    budget = MAX_SHAPE_KEYS - int(keep.sum())
    if budget > 0 and len(rest):
        keep[rest[::max(1, math.ceil(len(rest) / budget))]] = True
    return np.flatnonzero(keep)


# -- Blender scene helpers for the scene scripts ----------------------------------------------------
def points_object(context, name: str, points):
    """A vertex-only mesh object holding ``points`` (world space), linked to the scene."""
    import bpy
    pts = np.ascontiguousarray(points, dtype=np.float32).reshape(-1)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(pts) // 3)
    mesh.vertices.foreach_set("co", pts)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    context.scene.collection.objects.link(obj)
    return obj


def _material(name: str, rgba) -> object:
    import bpy
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.diffuse_color = rgba  # what Workbench (color type Material) and the Solid viewport show
    return mat


def _geometry_group(name: str):
    import bpy
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    tree.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    return tree, tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")


def _markers_group(radius: float, material):
    """Geometry nodes: a small icosphere instanced on every point, with ``material``."""
    tree, group_in, group_out = _geometry_group("FoilDemo_point_markers")
    ico = tree.nodes.new("GeometryNodeMeshIcoSphere")
    ico.inputs["Radius"].default_value = radius
    ico.inputs["Subdivisions"].default_value = 2
    instance = tree.nodes.new("GeometryNodeInstanceOnPoints")
    paint = tree.nodes.new("GeometryNodeSetMaterial")
    paint.inputs["Material"].default_value = material
    tree.links.new(group_in.outputs[0], instance.inputs["Points"])
    tree.links.new(ico.outputs["Mesh"], instance.inputs["Instance"])
    tree.links.new(instance.outputs["Instances"], paint.inputs["Geometry"])
    tree.links.new(paint.outputs["Geometry"], group_out.inputs[0])
    return tree


def guide_lines(context, name: str, vertices, edges, radius: float):
    """Thin black tubes along ``edges`` (the paper's guide lines), for the pictures only."""
    import bpy
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(np.asarray(vertices, dtype=float).tolist(), np.asarray(edges).tolist(), [])
    obj = bpy.data.objects.new(name, mesh)
    context.scene.collection.objects.link(obj)
    tree, group_in, group_out = _geometry_group("FoilDemo_guide_tubes")
    to_curve = tree.nodes.new("GeometryNodeMeshToCurve")
    circle = tree.nodes.new("GeometryNodeCurvePrimitiveCircle")
    circle.inputs["Radius"].default_value = radius
    circle.inputs["Resolution"].default_value = 8
    to_mesh = tree.nodes.new("GeometryNodeCurveToMesh")
    paint = tree.nodes.new("GeometryNodeSetMaterial")
    paint.inputs["Material"].default_value = _material("FoilDemo_guide", GUIDE_RGBA)
    tree.links.new(group_in.outputs[0], to_curve.inputs["Mesh"])
    tree.links.new(to_curve.outputs["Curve"], to_mesh.inputs["Curve"])
    tree.links.new(circle.outputs["Curve"], to_mesh.inputs["Profile Curve"])
    tree.links.new(to_mesh.outputs["Mesh"], paint.inputs["Geometry"])
    tree.links.new(paint.outputs["Geometry"], group_out.inputs[0])
    obj.modifiers.new("guide tubes", "NODES").node_group = tree
    return obj


def hide_reference(obj) -> None:
    """Keep a helper object in the file (wireframe in the viewport) but out of the renders."""
    obj.hide_render = True
    obj.display_type = "WIRE"


# -- display, camera, renders -----------------------------------------------------------------------
def _spacing(points: np.ndarray) -> float:
    from scipy.spatial import cKDTree
    dist, _ = cKDTree(points).query(points, k=2)
    nearest = dist[:, 1][dist[:, 1] > 0]
    return float(nearest.mean()) if len(nearest) else 0.0


def _setup_display(context, scene: DemoScene, cloud_obj, foil, points: np.ndarray, diag: float):
    """Red markers on the points, the foil translucent with its edges, white background."""
    import bpy
    foil_mat = _material("FoilDemo_foil", FOIL_RGBA)
    wire_mat = _material("FoilDemo_edges", WIRE_RGBA)
    foil.data.materials.append(foil_mat)
    foil.data.materials.append(wire_mat)  # slot 1: only the wireframe object uses it

    radius = (scene.point_radius * diag if scene.point_radius
              else min(0.02 * diag, max(0.3 * _spacing(points), 0.002 * diag)))
    markers = bpy.data.objects.new(f"{cloud_obj.name}_points", cloud_obj.data)
    context.scene.collection.objects.link(markers)
    markers.modifiers.new("red points", "NODES").node_group = _markers_group(
        radius, _material("FoilDemo_points", POINT_RGBA))

    wire = None
    if scene.wire:
        wire = bpy.data.objects.new(f"{foil.name}_edges", foil.data)  # shares mesh and shape keys
        context.scene.collection.objects.link(wire)
        modifier = wire.modifiers.new("edges", "WIREFRAME")
        modifier.thickness = 0.06 * _mean_edge(foil)
        modifier.use_replace = True
        modifier.use_even_offset = False
        modifier.material_offset = 1
        wire.hide_select = True

    world = bpy.data.worlds.new("FoilDemo_white")
    world.color = (1.0, 1.0, 1.0)
    sc = context.scene
    sc.world = world
    sc.render.engine = "BLENDER_WORKBENCH"
    sc.view_settings.view_transform = "Standard"  # white stays white
    shading = sc.display.shading
    shading.light = "STUDIO"
    shading.color_type = "MATERIAL"
    shading.show_specular_highlight = True
    shading.show_cavity = True  # ridges and valleys: shows shallow dents that flat shading hides
    shading.cavity_type = "BOTH"
    for screen in bpy.data.screens:  # the saved file's viewports show the same colours
        for area in screen.areas:
            for space in area.spaces:
                if space.type == "VIEW_3D":
                    space.shading.type = "SOLID"
                    space.shading.color_type = "MATERIAL"
    return foil_mat, wire


def _mean_edge(foil) -> float:
    from foil_addon import meshio
    V = meshio.read_positions(foil.data).astype(np.float64)
    edges = quality.unique_edges(meshio.read_faces(foil.data))[0]
    return float(np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1).mean())


def _place_camera(camera, centre, radius: float, view, aspect: float) -> None:
    """Point ``camera`` at ``centre`` from direction ``view`` so a sphere of ``radius`` fits."""
    from mathutils import Vector
    azimuth, elevation = (math.radians(a) for a in view)
    direction = Vector((math.cos(elevation) * math.cos(azimuth),
                        math.cos(elevation) * math.sin(azimuth), math.sin(elevation)))
    data = camera.data
    data.lens, data.sensor_width, data.sensor_fit = 50.0, 36.0, "AUTO"
    half = math.atan(0.5 * data.sensor_width / data.lens)   # across the longer side
    half_short = math.atan(math.tan(half) / max(aspect, 1.0 / aspect))
    distance = 1.05 * radius / math.sin(half_short)
    camera.location = Vector(centre) + distance * direction
    camera.rotation_euler = (-direction).to_track_quat("-Z", "Y").to_euler()
    data.clip_start, data.clip_end = distance * 0.01, distance * 10.0


def _stamp(sc, text: str | None) -> None:
    """Burn ``text`` into the render's corner (Blender's stamp note), or nothing."""
    render = sc.render
    for prop in render.bl_rna.properties:
        if prop.identifier.startswith("use_stamp_") and not prop.is_readonly:
            setattr(render, prop.identifier, False)
    render.use_stamp = text is not None
    if text is not None:
        render.use_stamp_note = True
        render.stamp_note_text = text
        render.stamp_font_size = max(10, sc.render.resolution_y // 28)
        render.stamp_foreground = (0.0, 0.0, 0.0, 1.0)
        render.stamp_background = (1.0, 1.0, 1.0, 0.0)


def _render(sc, path: Path, label: str | None) -> None:
    import bpy
    _stamp(sc, label)
    sc.render.filepath = str(path)
    sc.render.image_settings.file_format = "PNG"
    sc.render.image_settings.color_mode = "RGB"
    bpy.ops.render.render(write_still=True)


def _evaluated_positions(foil, depsgraph) -> np.ndarray:
    from foil_addon import meshio
    evaluated = foil.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        return meshio.read_positions(mesh).astype(np.float64)
    finally:
        evaluated.to_mesh_clear()


# -- plots and CSV ----------------------------------------------------------------------------------
def _pyplot():
    try:
        import matplotlib
    except ImportError:
        print("Foil demo: matplotlib is not available here; plots and the contact sheet are skipped "
              "(run with the project's .venv: bash scripts/demo.sh).", file=sys.stderr)
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _level_changes(stats) -> list[float]:
    it, level = np.asarray(stats["iteration"]), np.asarray(stats.get("level", []))
    if len(level) != len(it):
        return []
    return [float(it[i + 1]) for i in np.flatnonzero(np.diff(level) != 0)]


def windowed_step(result: WrapResult, window: int | None) -> tuple[np.ndarray, np.ndarray]:
    """(iterations, max over vertices of |x(t) - x(t - window)| / window) from the recorded frames,
    within one level: the mean step that the core's windowed epsilon test looks at."""
    if not window:
        return np.zeros(0), np.zeros(0)
    iterations = np.asarray(result.stats["iteration"])
    levels = np.asarray(result.stats.get("level", np.zeros_like(iterations)))
    last = {int(t): i for i, t in enumerate(iterations)}  # the last frame of each iteration
    xs, ys = [], []
    for t, i in sorted(last.items()):
        j = last.get(t - window)
        if j is None or levels[i] != levels[j]:
            continue
        step = np.linalg.norm(result.frames[i].astype(np.float64) - result.frames[j], axis=1).max()
        if xs and t > xs[-1] + 1:  # a gap (a new level's first iterations): break the line
            xs.append(np.nan)
            ys.append(np.nan)
        xs.append(t)
        ys.append(step / window)
    return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)


def _convergence_window() -> int | None:
    """The core's window for its mean-step epsilon test, if it has one."""
    from foil_addon.core import simulation
    window = getattr(simulation, "CONVERGENCE_WINDOW", None)
    return int(window) if isinstance(window, int) and window > 0 else None


def write_plots(stats: dict, epsilon: float | None, out: Path, title: str,
                mean_step: tuple[np.ndarray, np.ndarray] | None = None,
                window: int | None = None) -> list[Path]:
    """The paper's two plots, from ``result.stats`` (plus, on the first, the windowed mean step)."""
    plt = _pyplot()
    if plt is None:
        return []
    it = np.asarray(stats["iteration"], dtype=float)
    written = []
    for key, ylabel, name, log in (
            ("max_displacement", "max |x(t+1) - x(t)|  [cloud units]", "max_displacement.png", True),
            ("mean_nn_distance", "mean nearest-neighbour distance  [cloud units]",
             "mean_nn_distance.png", False)):
        if key not in stats:
            continue
        y = np.asarray(stats[key], dtype=float)
        ok = np.isfinite(y) & (y < 1e100) & ((y > 0) if log else True)
        fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
        (ax.semilogy if log else ax.plot)(it[ok], y[ok], color="#1f4e9c", lw=1.4,
                                          label=key.replace("_", " "))
        for k, x in enumerate(_level_changes(stats)):
            ax.axvline(x, color="0.6", ls=":", lw=1, label="subdivision" if k == 0 else None)
        if log and mean_step is not None and len(mean_step[0]):
            ax.semilogy(mean_step[0], mean_step[1], color="#e67e22", lw=1.0, alpha=0.9,
                        label=f"mean step over {window} iterations")
        if log and epsilon:
            ax.axhline(epsilon, color="#c0392b", ls="--", lw=1, label=f"epsilon = {epsilon:.2g}")
        ax.set_xlabel("iteration")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title}: " + ("maximal displacement" if log else "mean nearest-neighbour "
                                     "distance of foil vertices"), fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / name)
        plt.close(fig)
        written.append(out / name)
    return written


def write_csv(stats: dict, path: Path) -> None:
    keys = list(stats)
    columns = [np.asarray(stats[k]) for k in keys]
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(keys)
        for row in zip(*columns):
            writer.writerow([v.item() if hasattr(v, "item") else v for v in row])


def write_contact_sheet(images: list[tuple[Path, str]], path: Path, title: str) -> Path | None:
    """The renders side by side (two rows), each with its caption; a palette PNG (small)."""
    plt = _pyplot()
    if plt is None or not images:
        return None
    columns = math.ceil(len(images) / 2) if len(images) > 3 else len(images)
    rows = math.ceil(len(images) / columns)
    first = plt.imread(images[0][0])
    aspect = first.shape[0] / first.shape[1]
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.2 * aspect * rows + 0.5),
                             dpi=100, squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (image, caption) in zip(axes.flat, images):
        ax.imshow(plt.imread(image))
        ax.set_title(caption, fontsize=10)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    try:  # 256 colours: a third of the size, and the renders are flat-shaded anyway
        from PIL import Image
        with Image.open(path) as img:
            img.convert("RGB").quantize(256).save(path, optimize=True)
    except Exception:  # Pillow comes with matplotlib; the full-colour file is fine too
        pass
    return path


def write_animation(images: list[Path], path: Path, seconds_per_frame: float = 0.6) -> Path | None:
    """The renders in order as a looping GIF (the last held three times as long): the README's
    picture of a contraction."""
    try:
        from PIL import Image
    except ImportError:  # Pillow comes with matplotlib
        return None
    if not images:
        return None
    frames = [Image.open(image).convert("RGB").quantize(256) for image in images]
    durations = [int(1000 * seconds_per_frame)] * (len(frames) - 1) + [int(3000 * seconds_per_frame)]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=durations, loop=0,
                   optimize=True)
    return path


# -- the run ----------------------------------------------------------------------------------------
@dataclass
class Report:
    values: dict
    checks: dict

    @property
    def ok(self) -> bool:
        return all(self.checks.values())

    def line(self) -> str:
        v = self.values
        yes = {True: "yes", False: "NO"}
        failed = [name for name, good in self.checks.items() if not good]
        return (f"{v['scene']}: {v['points']} points -> {v['foil_vertices']} foil vertices, "
                f"{v['iterations']} iterations, {v['wrap_seconds']:.1f} s; "
                f"enclosed {100 * v['enclosed_fraction']:.1f}%; "
                f"closed 2-manifold {yes[v['closed_manifold']]}; "
                f"self-intersections {v['self_intersections']}; "
                f"min angle {v['min_angle']:.1f} deg; converged {yes[v['converged']]} -- "
                + ("OK" if not failed else "FAILED: " + ", ".join(failed)))


def measure(result: WrapResult, points: np.ndarray) -> tuple[dict, dict]:
    """The figures of the summary and the pass/fail checks, with the quality module."""
    V, F = np.asarray(result.vertices, dtype=np.float64), np.asarray(result.faces)
    diag = quality.bbox_diagonal(points)
    topo = quality.edge_topology(F)
    inside = quality.enclosure(V, F, points, SURFACE_TOL * diag)
    outside = np.flatnonzero(~inside)
    worst = (float(quality.point_mesh_distance(V, F, points[outside]).max()) if len(outside)
             else 0.0)
    crossings = len(quality.self_intersections(V, F, max_pairs=100_000))
    angles = quality.triangle_min_angles(V, F)
    values = dict(
        points=len(points), foil_vertices=len(V), foil_faces=len(F),
        iterations=int(result.iterations), converged=bool(result.converged),
        message=str(result.message), fixed_vertices=int(np.asarray(result.fixed).sum()),
        bbox_diagonal=diag, enclosure_tolerance=SURFACE_TOL * diag,
        enclosed_fraction=float(inside.mean()), points_outside=int(len(outside)),
        worst_outside_distance=worst, worst_outside_over_diagonal=worst / diag if diag else 0.0,
        closed_manifold=bool(topo.valid_closed_manifold and topo.components == 1),
        components=int(topo.components), euler=int(topo.euler), genus=topo.genus,
        self_intersections=crossings, min_angle=float(angles.min()),
        median_min_angle=float(np.median(angles)),
        faces_below_min_angle=int((angles < result.params.min_angle).sum()) if result.params
        else None,
    )
    checks = {
        "closed 2-manifold": values["closed_manifold"],
        "no self-intersections": crossings == 0,
        "every point enclosed": len(outside) == 0,
        "converged": values["converged"],
    }
    return values, checks


def _run(scene: DemoScene, args) -> Report:
    import bpy

    from foil_addon import api, props

    started = time.perf_counter()
    out: Path = args.out
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    sc = context.scene
    cloud_obj = scene.build(context)
    context.view_layer.update()
    points = api.points_from_object(cloud_obj, context.evaluated_depsgraph_get())
    diag = quality.bbox_diagonal(points)

    params = recording_params(scene.params)
    result, wrap_seconds = simulate(points, params, scene.name)
    values, checks = measure(result, points)
    values.update(scene=scene.name, title=scene.title, wrap_seconds=wrap_seconds)

    # the foil object, through the add-on's API (what the operator does), keyed for playback
    selection = playback_selection(result)
    keyed = replace(result, frames=result.frames[selection],
                    stats={k: np.asarray(v)[selection] for k, v in result.stats.items()})
    fpi = min(1.0, max(0.02, ANIMATION_FRAMES / max(1, result.iterations)))
    foil = api.create_foil_object(context, keyed, api.foil_name(cloud_obj.name),
                                  source_name=cloud_obj.name, frames_per_iteration=fpi)
    settings = sc.foil  # the panel shows what the demo used; "Wrap" there re-runs it
    props.settings_from_values(settings, params.as_dict())
    settings.source, settings.frames_per_iteration = cloud_obj, fpi

    foil_mat, wire = _setup_display(context, scene, cloud_obj, foil, points, diag)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    sc.collection.objects.link(camera)
    sc.camera = camera
    sc.render.resolution_x, sc.render.resolution_y = args.resolution
    sc.render.resolution_percentage = 100
    aspect = args.resolution[0] / args.resolution[1]
    first = result.frames[0].astype(np.float64)
    centre = 0.5 * (first.max(axis=0) + first.min(axis=0))
    _place_camera(camera, centre, float(np.linalg.norm(first - centre, axis=1).max()), scene.view,
                  aspect)

    # renders at the paper's iterations, each checked against the recorded frame it claims to show
    key_iterations = np.asarray(keyed.stats["iteration"])[api.playback_indices(keyed.stats["iteration"])]
    times, _ = api.keyframe_times(key_iterations, sc.frame_start, fpi)
    all_iterations = np.asarray(result.stats["iteration"])
    images, playback_error = [], 0.0
    wanted = [0, *[i for i in PAPER_ITERATIONS if i < result.iterations], int(result.iterations)]
    for asked in wanted:
        # the key of that iteration (if the core ever records fewer, the nearest one, named as such)
        gap = np.abs(key_iterations - asked)
        j = int(np.flatnonzero(gap == gap.min())[-1])
        iteration = int(key_iterations[j])
        frame = float(times[j])
        sc.frame_set(int(math.floor(frame)), subframe=frame - math.floor(frame))
        shown = _evaluated_positions(foil, context.evaluated_depsgraph_get())
        recorded = result.frames[int(np.flatnonzero(all_iterations == iteration)[-1])]
        playback_error = max(playback_error, float(np.abs(shown - recorded).max()))
        final = iteration == result.iterations
        name = "final.png" if final else f"iteration_{iteration:04d}.png"
        caption = (f"final, iteration {iteration}" if final else
                   "iteration 0 (initial sphere)" if iteration == 0 else f"iteration {iteration}")
        _render(sc, out / name, f"{scene.name}  {caption}")
        images.append((out / name, caption))

    # a closer, opaque view of the final foil
    foil_mat.diffuse_color = (*FOIL_RGBA[:3], 1.0)
    final_v = np.asarray(result.vertices)
    centre = 0.5 * (final_v.max(axis=0) + final_v.min(axis=0))
    _place_camera(camera, centre, float(np.linalg.norm(final_v - centre, axis=1).max()), scene.view,
                  aspect)
    _render(sc, out / "final_closeup.png", f"{scene.name}  final foil, {len(final_v)} vertices")
    foil_mat.diffuse_color = FOIL_RGBA
    first_v = result.frames[0].astype(np.float64)
    centre = 0.5 * (first_v.max(axis=0) + first_v.min(axis=0))
    _place_camera(camera, centre, float(np.linalg.norm(first_v - centre, axis=1).max()), scene.view,
                  aspect)
    _stamp(sc, None)

    epsilon = result.params.epsilon if result.params is not None else None
    window = _convergence_window()
    plots = write_plots(result.stats, epsilon, out, scene.name,
                        mean_step=windowed_step(result, window), window=window)
    write_csv(result.stats, out / "diagnostics.csv")
    sheet = write_contact_sheet(images, out / "contact_sheet.png", f"{scene.title}")
    animation = write_animation([p for p, _ in images], out / "contraction.gif")

    checks["shape keys replay the iterations"] = playback_error <= PLAYBACK_TOL * diag
    values["playback_error"] = playback_error

    sc.frame_set(sc.frame_start)  # open the file and press play: the contraction from the sphere
    blend = out / f"{scene.name}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), compress=True)

    shape_keys = len(foil.data.shape_keys.key_blocks) if foil.data.shape_keys else 0
    values.update(shape_keys=shape_keys, frame_start=sc.frame_start, frame_end=sc.frame_end,
                  frames_per_iteration=fpi, total_seconds=time.perf_counter() - started,
                  files=sorted(p.name for p in [blend, out / "diagnostics.csv", *plots,
                                                *(p for p, _ in images), out / "final_closeup.png",
                                                *([sheet] if sheet else []),
                                                *([animation] if animation else [])]))
    return Report(values, checks)


def run(scene: DemoScene, argv=None) -> int:
    """Build, wrap, render, plot, save, check; print the summary line. Returns the exit status:
    0 all checks passed, 1 a check failed, 2 the scene could not be run."""
    args = parse_args(scene, argv)
    args.out.mkdir(parents=True, exist_ok=True)
    summary_path = args.out / "summary.json"
    summary_path.unlink(missing_ok=True)
    import bpy

    import foil_addon
    registered = not hasattr(bpy.types.Scene, "foil")  # an installed, enabled Foil is used as is
    if registered:
        foil_addon.register()
    try:
        report = _run(scene, args)
    except Exception as exc:  # one line in the summary, the traceback above it
        traceback.print_exc()
        summary_path.write_text(json.dumps({"scene": scene.name, "title": scene.title,
                                            "error": f"{type(exc).__name__}: {exc}"}, indent=2))
        print(f"{scene.name}: ERROR {type(exc).__name__}: {exc}", flush=True)
        return 2
    finally:
        if registered:  # the bpy module hangs on exit while an add-on class is registered
            foil_addon.unregister()
    summary = dict(report.values, checks=report.checks, ok=report.ok, output=str(args.out))
    summary_path.write_text(json.dumps(summary, indent=2, default=_json_default))
    print(report.line(), flush=True)
    print(f"{scene.name}: results in {args.out}", flush=True)
    return 0 if report.ok else 1


def _json_default(value):
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def main(scene: DemoScene) -> None:
    """Entry point of a scene script; exits with ``run``'s status (Blender exits with it too)."""
    sys.exit(run(scene))
