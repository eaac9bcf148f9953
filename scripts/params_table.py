"""Print the README's parameter table, generated from ``foil_addon/core/params.py``.

    .venv/bin/python scripts/params_table.py              # print the Markdown table
    .venv/bin/python scripts/params_table.py --update README.md
        # replace what is between <!-- params:start --> and <!-- params:end -->, and, when
        # bench/summary.md exists, what is between <!-- bench:start --> and <!-- bench:end -->

Names, defaults, descriptions, units, paper symbols and groups are the metadata declared once
on each ``FoilParams`` field (read through ``foil_addon.paramspec``, as the panel and both command
lines do; no bpy), so a field the core adds or renames appears on the next run.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from foil_addon import paramspec  # noqa: E402  (reads core/params.py; no bpy)

START, END = "<!-- params:start -->", "<!-- params:end -->"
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


def replace_block(source: str, start: str, end: str, text: str, where: str) -> str:
    """``source`` with what is between the markers ``start`` and ``end`` replaced by ``text``."""
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    if not pattern.search(source):
        raise SystemExit(f"{where}: markers {start} ... {end} not found")
    return pattern.sub(lambda _m: f"{start}\n{text.strip()}\n{end}", source, count=1)


def update(path: Path, text: str) -> bool:
    """Write the parameter table (and bench/summary.md, if any) into ``path``; True if changed."""
    source = path.read_text()
    new = replace_block(source, START, END, text, str(path))
    if BENCH_SUMMARY.is_file():
        new = replace_block(new, BENCH_START, BENCH_END, BENCH_SUMMARY.read_text(), str(path))
    if new != source:
        path.write_text(new)
    return new != source


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--update", type=Path, metavar="README.md",
                        help="write the table between the params markers of this file")
    args = parser.parse_args(argv)
    text = table()
    if args.update:
        changed = update(args.update, text)
        print(f"{args.update}: {'updated' if changed else 'already up to date'} (parameters"
              + (", benchmark summary" if BENCH_SUMMARY.is_file() else "") + ")")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
