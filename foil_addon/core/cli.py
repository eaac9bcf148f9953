"""Command line: ``python -m foil_addon.core IN -o OUT [--pressure P ...]``.

One option per FoilParams field, generated from the dataclass so the two never drift; the help
text is each field's docstring. Bad input prints ``error: ...`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import sys
import time
import typing
from pathlib import Path

from .params import INTEGRATORS, FoilParams
from .fileio.pointio import MESH_SUFFIXES, POINT_SUFFIXES, read_points, write_mesh


def _field_docs() -> dict:
    """Attribute docstrings of FoilParams (the string literal after each field)."""
    try:
        tree = ast.parse(inspect.getsource(FoilParams))
    except (OSError, TypeError, SyntaxError):
        return {}
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def _base_type(hint):
    """int, float, bool or str from a hint such as ``int | None``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if args else hint


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m foil_addon.core",
        description="Wrap a point cloud in a closed triangle mesh by a contracting foil.")
    parser.add_argument("input", help=f"point file ({' '.join(POINT_SUFFIXES)})")
    parser.add_argument("-o", "--output", required=True,
                        help=f"mesh file to write ({' '.join(MESH_SUFFIXES)})")
    parser.add_argument("-q", "--quiet", action="store_true", help="do not print the summary")
    group = parser.add_argument_group("foil parameters (FoilParams; unset = its default)")
    hints = typing.get_type_hints(FoilParams)
    docs = _field_docs()
    for f in dataclasses.fields(FoilParams):
        kind = _base_type(hints[f.name])
        option = "--" + f.name.replace("_", "-")
        text = f"{docs.get(f.name, '')} (default: {f.default})".replace("%", "%%")
        if kind is bool:
            group.add_argument(option, action=argparse.BooleanOptionalAction,
                               default=argparse.SUPPRESS, help=text)
        elif f.name == "integrator":
            group.add_argument(option, choices=INTEGRATORS, default=argparse.SUPPRESS, help=text)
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
