"""What the Blender UI and the command line show of each ``FoilParams`` field (no bpy here).

Everything comes from the field's ``core.params.Meta`` (range, unit, paper symbol, group,
description): a field the core adds or renames appears in the panel and on the command line with
no edit here. This module only words it for the UI: Title Case labels, plain-text tooltips, and
the panel's hard limits derived from the core's bounds (an open bound moves a millionth inside,
so a value the panel lets through is one the core accepts: tests/core/test_paramspec.py).
"""

from __future__ import annotations

import re
from dataclasses import MISSING, dataclass, fields

import numpy as np

from .core import params as core_params
from .core.params import FoilParams, Meta

#: words Title Case leaves in lower case (Blender's label style)
_SMALL_WORDS = {"a", "an", "and", "as", "at", "by", "for", "from", "in", "of", "on", "or", "per",
                "the", "to"}


def title_case(text: str) -> str:
    words = text.replace("_", " ").split()
    return " ".join(w if i and w.lower() in _SMALL_WORDS else w[:1].upper() + w[1:]
                    for i, w in enumerate(words))


def plain_text(text: str) -> str:
    """One line, no reStructuredText markup: what a Blender tooltip shows."""
    return " ".join(re.sub(r"``?([^`]+)``?", r"\1", text).split())


@dataclass(frozen=True)
class ParamSpec:
    name: str
    kind: type            # int, float, bool or str
    nullable: bool        # None allowed ("Auto": derived from the cloud)
    default: object       # the FoilParams default (None for Auto)
    meta: Meta

    group = property(lambda self: self.meta.group)
    doc = property(lambda self: plain_text(self.meta.doc))
    unit = property(lambda self: self.meta.unit)
    is_length = property(lambda self: self.meta.length)
    precision = property(lambda self: self.meta.precision)
    choices = property(lambda self: self.meta.choices)
    soft_min = property(lambda self: self.meta.soft_min)
    soft_max = property(lambda self: self.meta.soft_max)

    @property
    def reference(self) -> str:
        return dict(core_params.GROUPS).get(self.group, "")

    @property
    def manual(self):
        """The value shown when "Auto" is switched off."""
        if self.meta.auto is not None:
            return self.meta.auto
        return self.default if self.default is not None else self.kind(1)

    @property
    def hard_min(self):
        low = self.meta.off if self.meta.off is not None else self.meta.min
        return self._inside(low, +1) if self.meta.min_open and self.meta.off is None else low

    @property
    def hard_max(self):
        return self._inside(self.meta.max, -1) if self.meta.max_open else self.meta.max

    def _inside(self, bound, direction):
        """The nearest value Blender can store strictly inside an open ``bound``."""
        if bound is None:
            return None
        if self.kind is int:
            return int(bound) + direction
        if bound == 0:  # a positive quantity: the smallest normal float, not a denormal
            return float(np.finfo(np.float32).tiny)
        # a millionth inside: survives float32 storage and clean_value's 7-digit rounding
        return float(np.float32(bound + direction * 1e-6 * max(1.0, abs(bound))))

    @property
    def label(self) -> str:
        return title_case(self.name)

    @property
    def auto_name(self) -> str:
        return f"{self.name}_auto"

    @property
    def tooltip(self) -> str:
        """Plain text: the description ("None" read as "Auto") and the unit in brackets."""
        unit = f" [{self.unit}]" if self.unit else ""
        return re.sub(r"\bNone\b", "Auto", self.doc) + unit

    @property
    def cli_flag(self) -> str:
        return "--" + self.name.replace("_", "-")


def _build_specs() -> tuple[ParamSpec, ...]:
    specs = []
    for f in fields(FoilParams):
        kind, nullable = core_params.KINDS[f.name]
        specs.append(ParamSpec(name=f.name, kind=kind, nullable=nullable,
                               default=None if f.default is MISSING else f.default,
                               meta=core_params.meta(f.name)))
    return tuple(specs)


SPECS: tuple[ParamSpec, ...] = _build_specs()
BY_NAME: dict[str, ParamSpec] = {s.name: s for s in SPECS}


def groups() -> list[tuple[str, str, list[ParamSpec]]]:
    """[(title, paper reference, specs)] in the paper's order."""
    return [(title, ref, [s for s in SPECS if s.group == title])
            for title, ref in core_params.GROUPS if any(s.group == title for s in SPECS)]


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
