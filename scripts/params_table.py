"""Print the parameter tables, generated from ``foil_addon/core/params.py``.

    .venv/bin/python scripts/params_table.py              # print the full Markdown table
    .venv/bin/python scripts/params_table.py --update README.md docs/parameters.md
        # in each file, replace what is between <!-- params:start --> and <!-- params:end --> (the
        # full table) and between <!-- params-short:start --> and <!-- params-short:end --> (one
        # line a parameter, the README's); when bench/summary.md exists, also what is between
        # <!-- bench:start --> and <!-- bench:end -->

Names, defaults, descriptions, units, paper symbols and groups are the metadata declared once
on each ``FoilParams`` field (read through ``foil_addon.paramspec``, as the panel and both command
lines do; no bpy), so a field the core adds or renames appears on the next run.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from foil_addon import paramspec  # reads core/params.py; no bpy

REPO = Path(__file__).resolve().parents[1]
START, END = "<!-- params:start -->", "<!-- params:end -->"
SHORT_START, SHORT_END = "<!-- params-short:start -->", "<!-- params-short:end -->"
BENCH_START, BENCH_END = "<!-- bench:start -->", "<!-- bench:end -->"
BENCH_SUMMARY = REPO / "bench" / "summary.md"   # written by bench/run.py

def _cell(text: str) -> str:
    text = re.sub(r"``([^`]+)``", r"`\1`", str(text))  # reST literals to Markdown
    return text.replace("|", "\\|").replace("\n", " ").strip()


def _unit(spec) -> str:
    # lengths are in the cloud's own units (scene units in Blender)
    return "cloud units" if spec.unit == "scene units" else (spec.unit or "—")


def _default(spec) -> str:
    if spec.default is None:
        return "auto"
    if isinstance(spec.default, str):
        return f"`{spec.default}`"
    if isinstance(spec.default, bool):
        return "on" if spec.default else "off"
    return f"`{spec.default:g}`" if isinstance(spec.default, float) else f"`{spec.default}`"


def _effect(spec) -> str:
    doc = spec.doc
    # "None: ..." is what "auto" means; keep it, worded for the table
    return _cell(re.sub(r"\bNone\b", "auto", doc)) or "—"


def table() -> str:
    lines = ["| Parameter | Paper | Default | Range | Unit | Effect |",
             "| --- | --- | --- | --- | --- | --- |"]
    for title, reference, specs in paramspec.groups():
        group = f"**{title}**" + (f" ({reference})" if reference else "")
        lines.append(f"| {group} | | | | | |")
        for spec in specs:
            lines.append(f"| `{spec.name}` | {_cell(spec.meta.paper or '—')} | "
                         f"{_default(spec)} | {_cell(spec.meta.describe_range() or '—')} | "
                         f"{_cell(_unit(spec))} | {_effect(spec)} |")
    return "\n".join(lines)


def _gist(text: str, limit: int = 72) -> str:
    """The first clause of a description, cut at a word before ``limit`` characters."""
    first = re.split(r"(?<=[a-z0-9)])[.] ", text, maxsplit=1)[0].rstrip(".")
    first = re.sub(r" \([^)]*\)$", "", first)
    return first if len(first) <= limit else first[:limit].rsplit(" ", 1)[0] + " …"


def short_table() -> str:
    """One row a parameter: name, the paper's symbol, default, unit and the first sentence."""
    lines = ["| Parameter | Paper | Default | What it does |", "| --- | --- | --- | --- |"]
    for title, _reference, specs in paramspec.groups():
        lines.append(f"| **{title}** | | | |")
        for spec in specs:
            lines.append(f"| `{spec.name}` | {_cell(spec.meta.paper or '—')} | {_default(spec)} | "
                         f"{_gist(_effect(spec))} |")
    return "\n".join(lines)


def replace_block(source: str, start: str, end: str, text: str, where: str) -> str:
    """``source`` with what is between the markers ``start`` and ``end`` replaced by ``text``."""
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    if not pattern.search(source):
        return source
    return pattern.sub(lambda _m: f"{start}\n{text.strip()}\n{end}", source, count=1)


def update(path: Path) -> bool:
    """Write the parameter tables whose markers ``path`` has (and bench/summary.md, if any);
    True if the file changed."""
    source = path.read_text()
    if START not in source and SHORT_START not in source:
        raise SystemExit(f"{path}: no {START} or {SHORT_START} markers")
    new = replace_block(source, START, END, table(), str(path))
    new = replace_block(new, SHORT_START, SHORT_END, short_table(), str(path))
    if BENCH_SUMMARY.is_file():
        new = replace_block(new, BENCH_START, BENCH_END, BENCH_SUMMARY.read_text(), str(path))
    if new != source:
        path.write_text(new)
    return new != source


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--update", type=Path, nargs="+", metavar="FILE",
                        help="write the tables between the params markers of these files")
    parser.add_argument("--short", action="store_true", help="print the one-line-a-parameter table")
    args = parser.parse_args(argv)
    for path in args.update or []:
        changed = update(path)
        print(f"{path}: {'updated' if changed else 'already up to date'} (parameters"
              + (", benchmark summary" if BENCH_SUMMARY.is_file() else "") + ")")
    if not args.update:
        print(short_table() if args.short else table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
