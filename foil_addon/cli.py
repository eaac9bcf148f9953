"""``blender -b --command foil IN -o OUT.blend [options]``: wrap a point file or an object of a .blend.

    blender -b --command foil cloud.ply -o cloud_foil.blend --pressure 2 --target-vertices 20000
    blender -b --command foil scene.blend --object Scan -o scene_foil.blend --preset "Quick preview"

IN is a point file (any type ``core.pointio.read_points`` reads: .ply .xyz .txt .csv .obj .npy),
which becomes a vertex-only mesh object named after the file in a new empty scene, or a .blend file
with ``--object NAME`` (default: its active object). OUT gets the source and its animated foil.
Every FoilParams field is an option (``--resolution``, ``--self-collision/--no-self-collision``,
``--epsilon auto`` ...); unset options keep the preset's value (default: the core's defaults).
Exit status: 0 done, 1 bad input or failure, 2 bad command line.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import bpy
import numpy as np

from . import api, meshio, paramspec, presets

COMMAND = "foil"


def _auto_or(kind):
    def parse(text: str):
        if text.strip().lower() in ("auto", "none"):
            return None
        return kind(text)
    parse.__name__ = kind.__name__
    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="blender -b --command foil", description=__doc__.split("\n\n")[0],
        epilog="Units: lengths are in the units of the input (scene units for a .blend).")
    parser.add_argument("input", help="point file, or .blend file (with --object)")
    parser.add_argument("-o", "--output", required=True, help="output .blend file")
    parser.add_argument("--object", help="object to wrap in a .blend input (default: the active one)")
    parser.add_argument("--name", help="name of the foil object (default: <source>_foil)")
    parser.add_argument("--preset", choices=list(presets.PRESETS), help="start from this preset")
    play = parser.add_argument_group("playback")
    play.add_argument("--frames-per-iteration", type=float, default=0.25,
                      help="scene frames per simulation iteration (default 0.25)")
    play.add_argument("--stride", type=int, default=1,
                      help="a shape key of every n-th recorded frame (default 1)")
    play.add_argument("--no-animation", action="store_true", help="final mesh only, no shape keys")
    play.add_argument("--fit-frame-range", action=argparse.BooleanOptionalAction, default=None,
                      help="set the scene's frame range to the contraction (default: yes for a "
                           "point file, no for a .blend, whose timeline is kept)")
    for title, ref, specs in paramspec.groups():
        group = parser.add_argument_group(f"{title} ({ref})" if ref else title)
        for spec in specs:
            text = spec.tooltip.replace("%", "%%")
            if spec.kind is bool:
                group.add_argument(spec.cli_flag, dest=spec.name, default=argparse.SUPPRESS,
                                   action=argparse.BooleanOptionalAction,
                                   help=f"{text} (default {spec.default})")
                continue
            kind = _auto_or(spec.kind) if spec.nullable else spec.kind
            extra = {"choices": list(spec.choices)} if spec.choices else {}
            default = "auto" if spec.default is None else spec.default
            group.add_argument(spec.cli_flag, dest=spec.name, type=kind, default=argparse.SUPPRESS,
                               metavar=spec.kind.__name__.upper() + ("|auto" if spec.nullable else ""),
                               help=f"{text} (default {default})", **extra)
    return parser


def params_from_args(args):
    """FoilParams from the preset (if any) and the parameter options given (absent = unchanged)."""
    values = presets.preset_values(args.preset) if args.preset else {}
    values.update({s.name: getattr(args, s.name) for s in paramspec.SPECS if hasattr(args, s.name)})
    return paramspec.params_from_values(values)


def _load_source(args):
    """(source object, its name in messages) in the current file; loads IN first."""
    path = os.path.abspath(args.input)
    if not os.path.isfile(path):
        raise ValueError(f"input file not found: {path}")
    if path.lower().endswith(".blend"):
        bpy.ops.wm.open_mainfile(filepath=path)
        if args.object:
            obj = bpy.data.objects.get(args.object)
            if obj is None:
                raise ValueError(f"{path} has no object named '{args.object}'")
        else:
            obj = bpy.context.view_layer.objects.active
            if obj is None:
                raise ValueError(f"{path} has no active object; name one with --object NAME")
        return obj
    from .core.fileio.pointio import read_points
    points = read_points(path)
    bpy.ops.wm.read_homefile(use_empty=True)
    name = os.path.splitext(os.path.basename(path))[0]
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", np.ascontiguousarray(points, dtype=np.float32).reshape(-1))
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def main(argv: list[str]) -> int:
    """The ``foil`` command; ``argv`` are the arguments after ``--command foil``."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse printed usage (or --help)
        return int(exc.code or 0)
    try:
        params = params_from_args(args)
        source = _load_source(args)
        started = time.perf_counter()
        foil, result = api.wrap_object(
            source, params, name=args.name, frames_per_iteration=args.frames_per_iteration,
            stride=args.stride, animate=not args.no_animation,
            fit_frame_range=(args.fit_frame_range if args.fit_frame_range is not None
                             else not args.input.lower().endswith(".blend")),
            callback=_progress_printer(params.max_iterations))
        print("foil:", api.summary(result, foil, time.perf_counter() - started))
        if not result.converged:
            print("foil: warning:", result.message, file=sys.stderr)
        output = os.path.abspath(args.output)
        os.makedirs(os.path.dirname(output), exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=output)
        print("foil: wrote", output)
        return 0
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"foil: error: {exc}", file=sys.stderr)
        return 1


def _progress_printer(total: int, interval: float = 2.0):
    last = [time.perf_counter()]

    def show(info) -> None:
        now = time.perf_counter()
        if now - last[0] >= interval or info.done:
            last[0] = now
            print(f"foil: iteration {info.iteration}/{total}, level {info.level}, "
                  f"max displacement {info.max_displacement:.3g}, {info.fixed_count} fixed", flush=True)
    return show


_handle = None


def register() -> None:
    global _handle
    _handle = bpy.utils.register_cli_command(COMMAND, main)


def unregister() -> None:
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
