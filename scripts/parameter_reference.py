"""Writes docs/cli.md's parameter reference from the engine's parameter table, between its
`<!-- parameters:begin -->` and `<!-- parameters:end -->` lines; with --check, fails when the page
says anything else (a ctest entry runs that).

    RILIEVO_MODULE_DIR=build/addon/rilievo python3 scripts/parameter_reference.py [--check] [PAGE]
"""
import argparse
import math
import os
import pathlib
import sys

BEGIN, END = "<!-- parameters:begin -->", "<!-- parameters:end -->"


def engine():
    if os.environ.get("RILIEVO_MODULE_DIR"):
        sys.path.insert(0, os.environ["RILIEVO_MODULE_DIR"])
        import _rilievo
        return _rilievo
    from rilievo import _rilievo
    return _rilievo


def shown(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, list):
        return " ".join(f"{v:g}" for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def allowed(p):
    if p["kind"] == "choice":
        return " \\| ".join(f"`{choice}`" for choice in p["choices"])
    if p["kind"] in ("switch", "direction"):
        return ""
    low, high = p["minimum"], p["maximum"]
    if math.isinf(high):
        return f"{'>' if p['minimum_open'] else '≥'} {low:g}"
    return f"{'(' if p['minimum_open'] else '['}{low:g}, {high:g}]"


def table(parameters):
    rows = ["| CLI | Python | default | range | unit | paper | panel | meaning |",
            "|---|---|---|---|---|---|---|---|"]
    for p in parameters:
        cli = f"`--no-{p['cli'][2:]}`" if p["kind"] == "switch" and p["default"] else f"`{p['cli']}`"
        default = f"`{shown(p['default'])}`" if p["default"] is not None else p["unset"]
        if p["default"] is not None and p["artist_default"] != p["default"]:
            default += f" (panel: `{shown(p['artist_default'])}`)"
        panel = p["label"] if p["for_artists"] else "—"
        meaning = p["help"] + (f"; unset: {p['unset']}" if p["unset"] and p["default"] is not None else "")
        rows.append(f"| {cli} | `{p['name']}` | {default} | {allowed(p)} | {p['unit']} | {p['symbol']} | {panel} | "
                    f"{meaning} |")
    relief = [r for r, p in zip(rows[2:], parameters) if p["scope"] == "relief"]
    making = [r for r, p in zip(rows[2:], parameters) if p["scope"] == "print"]
    return "\n".join(["", "Of the relief (`make_relief`, `ReliefSolver` and `make_printable` take them as keywords):", "",
                      *rows[:2], *relief, "",
                      "Ready to make (`make_printable` and the CLI; millimetres when a size is given):", "",
                      *rows[:2], *making, ""])


def main():
    arguments = argparse.ArgumentParser()
    arguments.add_argument("page", nargs="?", default=pathlib.Path(__file__).parents[1] / "docs" / "cli.md")
    arguments.add_argument("--check", action="store_true", help="fail unless the page already says this")
    args = arguments.parse_args()
    page = pathlib.Path(args.page)
    text = page.read_text()
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        sys.exit(f"parameter_reference: {page} needs one {BEGIN} line before one {END} line")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    written = head + BEGIN + "\n" + table(engine().parameters()) + "\n" + END + tail
    if args.check:
        if written != text:
            sys.exit(f"parameter_reference: {page} is not the parameter table's: run scripts/parameter_reference.py")
        print(f"parameter_reference: {page} says what the table says")
        return
    page.write_text(written)
    print(f"parameter_reference: wrote {page}")


main()
