#!/usr/bin/env python3
"""The docs stay true: every path docs/architecture.md's picture names exists, every relative link
in README.md and docs/*.md reaches a file (and a heading, when it names one), and the regions that
scripts write into keep their markers. Standard library only.

    python3 tests/docs/check_architecture.py [ROOT]     (ROOT: the repository, by default this one)

The picture is read as a tree: a line indented two spaces under an entry names a path inside it;
an entry is the text before the first run of two spaces, one path or several separated by ", ";
a line indented further than that is its description, continued.
"""
import os
import re
import sys

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "eval"))
import quality_table  # noqa: E402  (the markers it writes between)

FENCE = re.compile(r"^\s*(```|~~~)")
PATH = re.compile(r"^[\w.\-/]+$")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")
# Regions a script rewrites: (file, begin, end).
MARKERS = [("docs/quality.md", quality_table.BEGIN, quality_table.END),
           ("docs/cli.md", "<!-- parameters:begin -->", "<!-- parameters:end -->")]


def code_blocks(text):
    """The lines of each fenced code block: lists of (line number, line)."""
    blocks, block = [], None
    for number, line in enumerate(text.split("\n"), 1):
        if FENCE.match(line):
            if block is None:
                block = []
            else:
                blocks.append(block)
                block = None
        elif block is not None:
            block.append((number, line))
    return blocks


def prose(text, keep_lines=False):
    """(line number, line) outside fenced code blocks, inline code spans blanked; with
    keep_lines, the lines inside code blocks too, as empty ones."""
    inside = False
    for number, line in enumerate(text.split("\n"), 1):
        if FENCE.match(line):
            inside = not inside
            line = ""
        elif inside:
            line = ""
        else:
            line = re.sub(r"(`+).*?\1", "", line)
        if keep_lines or (line and not inside):
            yield number, line


def tree_paths(block):
    """(line number, path relative to the root, None) for every path a tree picture names, and
    (line number, None, why) for a line it cannot read."""
    parents = []  # (indent, path) of the entries above, innermost last
    last_indent = None
    for number, line in block:
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip(" "))
        if last_indent is not None and indent > last_indent + 2:
            continue  # a description carried on under its entry
        entry = re.split(r"\s{2,}", line.strip(), maxsplit=1)[0]
        names = [name.strip() for name in entry.split(",") if name.strip()]
        if not names or not all(PATH.match(name) for name in names):
            yield number, None, f"cannot read an entry in {line.strip()!r} (two spaces before a description)"
            continue
        while parents and parents[-1][0] >= indent:
            parents.pop()
        base = parents[-1][1] if parents else ""
        for name in names:
            path = base + ("/" if base and not base.endswith("/") else "") + name
            yield number, path, None
        parents.append((indent, path))
        last_indent = indent


def slugs(text):
    """The anchors GitHub gives a Markdown file's headings."""
    seen, anchors = {}, set()
    for _, line in prose(text):
        match = HEADING.match(line)
        if not match:
            continue
        slug = re.sub(r"[^\w\- ]", "", match.group(2).lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        anchors.add(slug if count == 0 else f"{slug}-{count}")
    return anchors


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                           os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    problems = []

    architecture = os.path.join(root, "docs", "architecture.md")
    with open(architecture, encoding="utf-8") as file:
        blocks = code_blocks(file.read())
    named = 0
    for block in blocks:
        for number, path, unreadable in tree_paths(block):
            if unreadable:
                problems.append(f"docs/architecture.md:{number}: {unreadable}")
                continue
            named += 1
            full = os.path.join(root, path)
            exists = os.path.isdir(full) if path.endswith("/") else os.path.isfile(full)
            if not exists:
                problems.append(f"docs/architecture.md:{number}: names {path}, which does not exist")
    if named == 0:
        problems.append("docs/architecture.md: its picture names no path")

    pages = ["README.md"] + sorted(os.path.join("docs", name) for name in os.listdir(os.path.join(root, "docs"))
                                   if name.endswith(".md"))
    texts = {}
    for page in pages:
        with open(os.path.join(root, page), encoding="utf-8") as file:
            texts[os.path.normpath(page)] = file.read()
    links = 0
    for page, text in texts.items():
        outside = "\n".join(line for _, line in prose(text, keep_lines=True))  # a link may span lines
        for match in LINK.finditer(outside):
            target, number = match.group(1), outside.count("\n", 0, match.start()) + 1
            if SCHEME.match(target):
                continue
            links += 1
            path, _, anchor = target.partition("#")
            resolved = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
            if not os.path.exists(os.path.join(root, resolved)):
                problems.append(f"{page}:{number}: links to {target}, but {resolved} does not exist")
            elif anchor and anchor not in slugs(texts.get(resolved, "")):
                problems.append(f"{page}:{number}: links to {target}, but {resolved} has no heading #{anchor}")

    for page, begin, end in MARKERS:
        text = texts.get(os.path.normpath(page), "")
        if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
            problems.append(f"{page}: needs one {begin} line and, after it, one {end} line")

    for problem in problems:
        print(problem)
    print(f"check_architecture: {named} paths in docs/architecture.md, {links} relative links in "
          f"{len(pages)} pages: {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
