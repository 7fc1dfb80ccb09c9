#!/usr/bin/env python3
"""Perspective against orthographic reliefs of every shared mesh, at alpha = 0.7 and 0.35.

Each mesh is seen along its view of tests/data/shared_views.json, orthographically and from an eye
on that view at twice the mesh's bounding-box diagonal from its centre (a portrait distance: the
near side about a third larger than the far one). Reported per run: mNA, front_visible_kept,
front_cut, the depth ratio and the seconds, and for the perspective run the largest sine between a
relief vertex's ray from the eye and its input vertex's (0 within rounding: every vertex on its
ray). With the build's module:

    RILIEVO_MODULE_DIR=build/native tests/eval/perspective_table.py --meshes ../shared/meshes --out docs/quality.md

Into a file with perspective-table:begin and perspective-table:end comment lines the table replaces
what is between them; any other file gets the table alone.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.environ.get("RILIEVO_MODULE_DIR", ""))
import _rilievo  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
BEGIN, END = "<!-- perspective-table:begin -->", "<!-- perspective-table:end -->"
ALPHAS = (0.7, 0.35)


def largest_off_ray(model, relief, eye):
    a, b = model - eye, relief - eye
    a /= np.linalg.norm(a, axis=1)[:, None]
    b /= np.linalg.norm(b, axis=1)[:, None]
    return float(np.linalg.norm(np.cross(a, b), axis=1).max())


def run(vertices, faces, view, alpha, eye):
    started = time.perf_counter()
    made = _rilievo.make_relief(vertices, faces, view=view, alpha=alpha, eye=eye, frame="input", threads=1)
    seconds = time.perf_counter() - started
    quality = made["report"]["quality"]
    off = largest_off_ray(vertices, made["vertices"], np.array(eye)) if eye is not None else None
    return quality, seconds, off


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--meshes", required=True)
    parser.add_argument("--views", default=os.path.join(HERE, "..", "data", "shared_views.json"))
    parser.add_argument("--out")
    args = parser.parse_args()
    views = json.load(open(args.views))
    rows = ["| mesh | kind | α | mNA ortho → eye | kept ortho → eye | cut | depth ratio ortho → eye | "
            "seconds ortho → eye | off its ray |", "|---|---|---|---|---|---|---|---|---|"]
    gaps = {"scan": [], "multi-part": [], "hard surface": []}
    for kind, label in (("single_part", "scan"), ("multi_part", "multi-part"), ("hard_surface", "hard surface")):
        for name, view in views[kind].items():
            path = os.path.join(args.meshes, name)
            if not os.path.exists(path):
                continue
            vertices, faces = _rilievo.read_mesh(path)[:2]
            centre = 0.5 * (vertices.min(0) + vertices.max(0))
            diagonal = float(np.linalg.norm(vertices.max(0) - vertices.min(0)))
            direction = np.asarray(view, dtype=float) / np.linalg.norm(view)
            eye = (centre - 2.0 * diagonal * direction).tolist()
            for alpha in ALPHAS:
                ortho, ortho_s, _ = run(vertices, faces, view, alpha, None)
                seen, seen_s, off = run(vertices, faces, view, alpha, eye)
                gaps[label].append(seen["mna_deg"] - ortho["mna_deg"])
                rows.append(f"| {name} | {label} | {alpha} | {ortho['mna_deg']:.2f} → {seen['mna_deg']:.2f} | "
                            f"{ortho['front_visible_kept']:.4f} → {seen['front_visible_kept']:.4f} | "
                            f"{ortho['front_cut']:g} → {seen['front_cut']:g} | "
                            f"{ortho['depth_ratio']:.3f} → {seen['depth_ratio']:.3f} | "
                            f"{ortho_s:.2f} → {seen_s:.2f} | {off:.1e} |")
                print(rows[-1], flush=True)
    summary = "; ".join(f"{label}: mean {np.mean(g):+.2f}° over {len(g)} runs (from {min(g):+.2f}° to {max(g):+.2f}°)"
                        for label, g in gaps.items() if g)
    table = "\n".join(rows) + f"\n\nThe eye's mNA less the orthographic one — {summary}.\n"
    if not args.out:
        print(table)
        return
    text = open(args.out).read() if os.path.exists(args.out) else ""
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN) + len(BEGIN)] + "\n" + table + text[text.index(END):]
    else:
        text = table
    with open(args.out, "w") as out:
        out.write(text)


main()
