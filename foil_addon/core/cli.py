"""Command line: ``python -m foil_addon.core IN -o OUT [--pressure P ...]``.

One option per FoilParams field, generated from the dataclass so the two never drift; the help
text is each field's metadata (description, unit, allowed values). Bad input prints
``error: ...`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from .params import KINDS, FoilParams, meta
from .fileio.pointio import MESH_SUFFIXES, POINT_SUFFIXES, read_points, write_mesh


def _help(name: str, default) -> str:
    """A field's description, allowed values and default, from its metadata."""
    info = meta(name)
    allowed = info.describe_range()
    unit = f" [{info.unit}]" if info.unit else ""
    text = f"{info.doc}{unit}" + (f" Allowed: {allowed}." if allowed else "")
    return f"{text} (default: {default})".replace("%", "%%")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m foil_addon.core",
        description="Wrap a point cloud in a closed triangle mesh by a contracting foil.")
    parser.add_argument("input", help=f"point file ({' '.join(POINT_SUFFIXES)})")
    parser.add_argument("-o", "--output", required=True,
                        help=f"mesh file to write ({' '.join(MESH_SUFFIXES)})")
    parser.add_argument("-q", "--quiet", action="store_true", help="do not print the summary")
    group = parser.add_argument_group("foil parameters (FoilParams; unset = its default)")
    for f in dataclasses.fields(FoilParams):
        kind, _nullable = KINDS[f.name]
        option = "--" + f.name.replace("_", "-")
        text = _help(f.name, f.default)
        if kind is bool:
            group.add_argument(option, action=argparse.BooleanOptionalAction,
                               default=argparse.SUPPRESS, help=text)
        elif meta(f.name).choices:
            group.add_argument(option, choices=meta(f.name).choices, default=argparse.SUPPRESS,
                               help=text)
        else:
            group.add_argument(option, type=kind, default=argparse.SUPPRESS, help=text,
                               metavar=f.name.upper())
    return parser


def params_from_args(ns: argparse.Namespace) -> FoilParams:
    names = {f.name for f in dataclasses.fields(FoilParams)}
    return FoilParams(**{k: v for k, v in vars(ns).items() if k in names})


def main(argv=None) -> int:
    ns = build_parser().parse_args(argv)
    try:
        from .simulation import wrap  # the lead's module; imported late so --help always works

        params = params_from_args(ns)
        if Path(ns.output).suffix.lower() not in MESH_SUFFIXES:
            raise ValueError(f"{ns.output}: the output must end in {' or '.join(MESH_SUFFIXES)}")
        start = time.perf_counter()
        points = read_points(ns.input)
        result = wrap(points, params)
        write_mesh(ns.output, result.vertices, result.faces)
    except (ValueError, OSError, NotImplementedError, ImportError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not ns.quiet:
        print(f"points={len(points)} vertices={len(result.vertices)} faces={len(result.faces)} "
              f"iterations={result.iterations} converged={result.converged} "
              f"collapses={result.collapses} edge_flips={result.edge_flips} "
              f"seconds={time.perf_counter() - start:.2f}")
    return 0
