#!/usr/bin/env python3
"""Whether two `rilievo` commands make the same files: each shared mesh's relief (OBJ) and report
(its timings left out), and a few kept and filled solids (STL) — the check that a change meant to
keep behaviour kept it. Reliefs are compared byte for byte; reports' numbers to a billionth (the
parallel solves round their last bits differently from run to run); solids as sets of triangles
(the filled solid's mesher writes them in an order that changes from run to run).

    scripts/same_outputs.py BEFORE_RILIEVO AFTER_RILIEVO

The meshes are ../shared/meshes, each seen from the view tests/data/shared_views.json gives it.
Prints each comparison and exits 1 when any differs. A case that differs is run again by both, up
to five times each: it is the same when some run of one matches some run of the other.
"""
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared", "meshes")
SOLIDS = ("armadillo-oded.obj", "spider.obj", "truck.obj")


def without_timings(report):
    report.pop("seconds", None)
    if "print" in report and "solid" in report["print"]:
        report["print"]["solid"].pop("seconds", None)
        report["print"]["solid"].pop("step_seconds", None)
    return report


def first_difference(a, b, path="report"):
    """Where two reports first part (numbers to a billionth), or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                return f"{path}.{key}: only in one"
            found = first_difference(a[key], b[key], f"{path}.{key}")
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{path}[{i}]")
            if found:
                return found
        return None
    if isinstance(a, float) and isinstance(b, (int, float)) or isinstance(b, float) and isinstance(a, (int, float)):
        return None if math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12) else f"{path}: {a!r} against {b!r}"
    return None if a == b else f"{path}: {str(a)[:60]} against {str(b)[:60]}"


def triangles(stl):
    """A binary STL's triangles as a sorted list, each from its least corner with its orientation."""
    count = int.from_bytes(stl[80:84], "little")
    found = []
    for i in range(count):
        corners = struct.unpack_from("<9f", stl, 84 + 50 * i + 12)
        corners = [corners[0:3], corners[3:6], corners[6:9]]
        first = corners.index(min(corners))
        found.append(tuple(corners[first:] + corners[:first]))
    return sorted(found)


def differences(a, b):
    """What differs between two runs' files: each file's name, the report's first difference."""
    found = [k for k in a if k != "report" and a[k] != b.get(k)]
    report = first_difference(a["report"], b["report"])
    return found + ([report] if report else [])


def made(cli, mesh, view, folder, extra):
    relief, report = os.path.join(folder, "relief.obj"), os.path.join(folder, "report.json")
    subprocess.run([cli, mesh, relief, "--view", *map(str, view), "--report", report, "--quiet", *extra], check=True)
    files = {"relief": open(relief, "rb").read(), "report": without_timings(json.load(open(report)))}
    for name in os.listdir(folder):
        if name.startswith("solid"):
            files[name] = triangles(open(os.path.join(folder, name), "rb").read())
    return files


def main():
    before, after = sys.argv[1:3]
    views = json.load(open(os.path.join(ROOT, "tests", "data", "shared_views.json")))
    cases = [(name, view, []) for group in ("single_part", "multi_part") for name, view in views[group].items()]
    for name in SOLIDS:
        for undercuts in ("keep", "fill"):
            view = views["single_part"].get(name) or views["multi_part"][name]
            cases.append((name, view, ["--width-mm", "80", "--depth-mm", "8", "--base-mm", "2", "--resolution-mm", "0.4",
                                       "--undercuts", undercuts, "--solid", "SOLID"]))
    differ = 0
    for name, view, extra in cases:
        mesh = os.path.join(SHARED, name)
        if not os.path.exists(mesh):
            print(f"same_outputs: {mesh} not found, skipped")
            continue

        def run(cli):
            with tempfile.TemporaryDirectory(prefix="rilievo_same_") as folder:
                return made(cli, mesh, view, folder, [os.path.join(folder, "solid.stl") if a == "SOLID" else a for a in extra])

        # The solves round their last bits differently now and then, which can move a filled
        # solid's face or two: a case is the same when some run of the second command makes what
        # some run of the first made (up to five of each).
        befores, afters = [run(before)], [run(after)]
        while not any(not differences(x, y) for x in befores for y in afters) and len(afters) < 5:
            befores.append(run(before))
            afters.append(run(after))
        matched = any(not differences(x, y) for x in befores for y in afters)
        what = f"undercuts {extra[extra.index('--undercuts') + 1]}" if extra else "relief"
        if matched:
            print(f"same_outputs: {name} ({what}): the same" + (f" (after {len(afters)} runs of each)" if len(afters) > 1 else ""))
            continue
        differ += 1
        print(f"same_outputs: {name} ({what}): DIFFERENT in {len(afters)} runs of each: {'; '.join(differences(befores[0], afters[0]))}")
    print(f"same_outputs: {len(cases) - differ} of {len(cases)} the same")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
