#!/usr/bin/env python3
"""The core's includes run one way: a file of native/src/LAYER/ includes ("...") only files of its
own layer or of a layer before it in native/src/README.md's table, the order written there alone.
Standard library only.

    python3 tests/docs/check_layers.py [ROOT]     (ROOT: the repository, by default this one)

Prints every include that runs back up, and their count; exits 1 when there is one, or when a
folder, a file or an include is not where the table says.
"""
import os
import re
import sys

ROW = re.compile(r"^\|\s*`([a-z_]+)/`\s*\|")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def layers(readme):
    """The layers in the table's order, lowest first."""
    with open(readme, encoding="utf-8") as text:
        return [match.group(1) for match in map(ROW.match, text) if match]


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))
    source = os.path.join(root, "native", "src")
    order = layers(os.path.join(source, "README.md"))
    problems, upward = [], 0
    if not order:
        problems.append("native/src/README.md lists no layer")
    for entry in sorted(os.listdir(source)):
        path = os.path.join(source, entry)
        if os.path.isdir(path) and entry not in order:
            problems.append(f"native/src/{entry}/ is in no layer of native/src/README.md")
        elif os.path.isfile(path) and entry != "README.md":
            problems.append(f"native/src/{entry} is in no layer's folder")
    for layer in order:
        folder = os.path.join(source, layer)
        if not os.path.isdir(folder):
            problems.append(f"native/src/README.md names {layer}/, which is not there")
            continue
        for name in sorted(os.listdir(folder)):
            with open(os.path.join(folder, name), encoding="utf-8") as text:
                for included in INCLUDE.findall(text.read()):
                    where = f"native/src/{layer}/{name}"
                    target = included.split("/")[0] if "/" in included else None
                    if target not in order:
                        problems.append(f"{where} includes \"{included}\", not a file of a layer")
                    elif not os.path.exists(os.path.join(source, included)):
                        problems.append(f"{where} includes \"{included}\", which is not there")
                    elif order.index(target) > order.index(layer):
                        upward += 1
                        problems.append(f"{where} ({layer}) includes \"{included}\" from {target}, a layer above it")
    for problem in problems:
        print(f"check_layers: {problem}")
    print(f"check_layers: {upward} includes run back up between layers ({' < '.join(order)})")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
