"""What the Blender UI and the command line know about each ``FoilParams`` field (no bpy here).

The field list, types, defaults, docstrings and paper groups are read from ``core/params.py`` itself
(the dataclass fields, their attribute docstrings, and the ``# -- Group (Section ...) ---`` comments
that separate them), so a field the core adds or renames shows up in the panel and on the command
line without an edit here. ``UI`` adds only what the source cannot say: units, ranges and the value
an "Auto" toggle falls back to. A field missing from ``UI`` still works with neutral settings (the
tests flag it so it gets its units).
"""

from __future__ import annotations

import ast
import inspect
import re
import textwrap
from dataclasses import MISSING, dataclass, fields

from .core import params as params_module
from .core.params import FoilParams

#: units, hard/soft ranges (hard ones mirror ``core.params.validate``) and manual values for "Auto".
UI: dict[str, dict] = {
    "resolution": dict(unit="vertices", min=12, max=2_000_000, soft_max=200_000, manual=642),
    "subdivisions": dict(unit="levels", min=0, max=6, manual=2),
    "target_vertices": dict(unit="vertices", min=12, max=4_000_000, soft_max=500_000, manual=20_000),
    "margin": dict(unit="fraction of the cloud radius", min=1e-3, max=10.0, soft_max=1.0),
    "pressure": dict(unit="dimensionless", min=1e-6, soft_max=10.0),
    "attraction": dict(unit="dimensionless, 0 = the paper's uniform pressure", min=0.0, soft_max=10.0),
    "stiffness": dict(unit="dimensionless", min=1e-6, soft_max=10.0),
    "mass": dict(unit="dimensionless", min=1e-6, soft_max=10.0),
    "rest_length_ratio": dict(unit="fraction of the mean edge length", min=1e-3, max=1.5),
    "tension_only": dict(unit=""),
    "damping": dict(unit="dimensionless", min=1e-6, soft_max=20.0, manual=2.0),
    "time_step": dict(unit="dimensionless time", min=1e-6, soft_max=1.0, manual=0.05),
    "integrator": dict(unit=""),
    "snapping_tolerance": dict(unit="scene units", length=True, min=1e-9, manual=0.01, precision=5),
    "distance_factor_strength": dict(unit="dimensionless", min=0.0, soft_max=10.0),
    "contact_thickness": dict(unit="scene units", length=True, min=1e-9, manual=0.001, precision=6),
    "support_radius": dict(unit="scene units", length=True, min=1e-9, manual=0.05, precision=5),
    "self_collision": dict(unit=""),
    "smoothing": dict(unit="lambda, 0 = off", min=0.0, max=0.999),
    "smoothing_interval": dict(unit="iterations", min=1, soft_max=100),
    "smoothing_passes": dict(unit="passes per step", min=1, soft_max=20),
    "split_length": dict(unit="mean edges, 0 = off", min=0.0, max=100.0, soft_max=10.0),
    "collapse_length": dict(unit="mean edges, 0 = off", min=0.0, max=0.99),
    "edge_flips": dict(unit=""),
    "min_angle": dict(unit="degrees", min=0.0, max=59.9),
    "epsilon": dict(unit="scene units", length=True, min=1e-12, manual=1e-4, precision=6),
    "max_iterations": dict(unit="iterations", min=1, soft_max=20_000),
    "record_every": dict(unit="iterations", min=1, soft_max=100),
    "max_frames": dict(unit="frames", min=2, soft_max=2000),
}

_GROUP_LINE = re.compile(r"^\s*#\s*--\s*(?P<title>[^(-][^(]*?)\s*(?:\((?P<ref>[^)]*)\))?\s*-*\s*$")
_FIELD_LINE = re.compile(r"^\s{4}(?P<name>[A-Za-z_]\w*)\s*:")


@dataclass(frozen=True)
class ParamSpec:
    name: str
    kind: type            # int, float, bool or str
    nullable: bool        # None allowed ("Auto": derived from the cloud)
    default: object       # the FoilParams default (None for Auto)
    group: str            # paper group title, e.g. "Physics"
    reference: str        # e.g. "Section 2.1-2.2"
    doc: str              # the field's docstring, one paragraph
    unit: str
    is_length: bool
    hard_min: float | None
    hard_max: float | None
    soft_min: float | None
    soft_max: float | None
    manual: object        # value shown when "Auto" is switched off
    precision: int = 4    # digits Blender shows for floats
    choices: tuple = ()   # for str fields

    @property
    def label(self) -> str:
        return self.name.replace("_", " ").capitalize()

    @property
    def auto_name(self) -> str:
        return f"{self.name}_auto"

    @property
    def tooltip(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        return re.sub(r"\bNone\b", "Auto", self.doc) + unit

    @property
    def cli_flag(self) -> str:
        return "--" + self.name.replace("_", "-")


def _kind_of(annotation) -> tuple[type, bool]:
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    parts = [p.strip() for p in str(text).replace("Optional[", "").rstrip("]").split("|")]
    nullable = "None" in parts or "NoneType" in parts
    names = [p for p in parts if p not in ("None", "NoneType")]
    kinds = {"int": int, "float": float, "bool": bool, "str": str}
    if len(names) != 1 or names[0] not in kinds:
        raise TypeError(f"FoilParams field type {text!r} is not one the add-on can show")
    return kinds[names[0]], nullable


def _source_layout() -> tuple[dict[str, str], dict[str, tuple[str, str]]]:
    """Field docstrings and paper groups, read from the source of ``FoilParams``."""
    try:
        source = textwrap.dedent(inspect.getsource(FoilParams))
    except (OSError, TypeError):  # no source shipped: fall back to one group, no tooltips
        return {}, {}
    docs: dict[str, str] = {}
    body = ast.parse(source).body[0].body
    for node, after in zip(body, body[1:] + [None]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[node.target.id] = " ".join(after.value.value.split())
    groups: dict[str, tuple[str, str]] = {}
    current = ("Parameters", "")
    for line in source.splitlines():
        if m := _GROUP_LINE.match(line):
            current = (m.group("title").strip(), (m.group("ref") or "").strip())
        elif m := _FIELD_LINE.match(line):
            groups[m.group("name")] = current
    return docs, groups


def _build_specs() -> tuple[ParamSpec, ...]:
    docs, groups = _source_layout()
    specs = []
    for f in fields(FoilParams):
        kind, nullable = _kind_of(f.type)  # a string: params.py uses postponed annotations
        default = None if f.default is MISSING else f.default
        ui = UI.get(f.name, {})
        manual = ui.get("manual", default if default is not None else kind(1))
        choices = tuple(getattr(params_module, f.name.upper() + "S", ())) if kind is str else ()
        group, ref = groups.get(f.name, ("Parameters", ""))
        specs.append(ParamSpec(
            name=f.name, kind=kind, nullable=nullable, default=default, group=group, reference=ref,
            doc=docs.get(f.name, ""), unit=ui.get("unit", ""), is_length=ui.get("length", False),
            hard_min=ui.get("min"), hard_max=ui.get("max"), soft_min=ui.get("soft_min"),
            soft_max=ui.get("soft_max"), manual=manual, precision=ui.get("precision", 4),
            choices=choices))
    return tuple(specs)


SPECS: tuple[ParamSpec, ...] = _build_specs()
BY_NAME: dict[str, ParamSpec] = {s.name: s for s in SPECS}


def groups() -> list[tuple[str, str, list[ParamSpec]]]:
    """[(title, paper reference, specs)] in source order."""
    out: dict[str, tuple[str, list[ParamSpec]]] = {}
    for spec in SPECS:
        out.setdefault(spec.group, (spec.reference, []))[1].append(spec)
    return [(title, ref, specs) for title, (ref, specs) in out.items()]


def clean_value(spec: ParamSpec, value):
    """A Blender property value as the FoilParams field wants it.

    Blender stores floats in single precision (0.15 comes back as 0.15000000596); rounding to 7
    significant digits gives back the number the user typed.
    """
    if value is None:
        return None
    try:
        if spec.kind is float:
            return float(f"{float(value):.7g}")
        if spec.kind is int:
            return int(value)
    except (TypeError, ValueError):
        kind = "a number" if spec.kind is float else "an integer"
        raise ValueError(f"Foil parameter {spec.name} must be {kind}, got {value!r}.") from None
    if spec.kind is bool:
        return bool(value)
    return str(value)


def params_from_values(values: dict) -> FoilParams:
    """FoilParams from {field: value}; unknown keys are an error naming them (ValueError)."""
    unknown = sorted(set(values) - set(BY_NAME))
    if unknown:
        raise ValueError(f"unknown Foil parameter(s): {', '.join(unknown)}; "
                         f"known: {', '.join(BY_NAME)}")
    return FoilParams(**{k: clean_value(BY_NAME[k], v) for k, v in values.items()})
