#!/usr/bin/env python3
"""docs/printing.md's table of kept solids: each case made by one or more `rilievo` commands in turn,
one run at a time on the same machine, with its seconds (the plate stage's own, from the report,
and the command's), peak memory (/usr/bin/time's %M), facets and 3MF size.

    scripts/bench_solids.py build/rilievo [--before OLD_RILIEVO] [--timeout S] [--only NAME ...] \
        [--resolutions MM ...] > table.md

The sample is generated (rilievo_shapes, beside the command); the other cases are meshes of
../shared/meshes, skipped, saying so, when it is absent. A run that passes --timeout is stopped and
shown as such.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared", "meshes")
# (label, mesh, view, depth mm, margin mm): the README's sample, a scan, a many-part model and a
# thin-limbed figure, each 120 mm wide on a 3 mm plate.
CASES = [
    ("the sample (skeleton, 3 subdivisions)", None, (0, 0, -1), 9.0, 5.0),
    ("a scan (armadillo-oded)", "armadillo-oded.obj", (0, 0, -1), 12.0, 0.0),
    ("many parts (truck, 50)", "truck.obj", (0, 0, -1), 12.0, 0.0),
    ("a thin-limbed figure (human-neutral-smplx)", "human-neutral-smplx.obj", (0, 0, -1), 12.0, 0.0),
]
RESOLUTIONS = (0.4, 0.2, 0.1)


def run(cli, mesh, view, depth, margin, resolution, folder, timeout):
    solid, report, timing = (os.path.join(folder, name) for name in ("solid.3mf", "report.json", "time.txt"))
    for path in (solid, report):
        if os.path.exists(path):
            os.remove(path)
    command = ["/usr/bin/time", "-f", "%e %M", "-o", timing, cli, mesh, os.path.join(folder, "relief.obj"),
               "--view", *map(str, view), "--width-mm", "120", "--depth-mm", str(depth), "--base-mm", "3",
               "--margin-mm", str(margin), "--resolution-mm", str(resolution), "--solid", solid, "--report", report,
               "--quiet"]
    # In a session of its own, so a run stopped at the timeout is stopped whole (time and rilievo),
    # not left busy on a core the next runs are measured on.
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True) as process:
        try:
            _, stderr = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            return {"timeout": timeout}
    finished = subprocess.CompletedProcess(command, process.returncode, "", stderr)
    if finished.returncode != 0:
        return {"error": finished.stderr.strip().splitlines()[-1]}
    wall, kilobytes = open(timing).read().split()[-2:]
    printed = json.load(open(report))["print"]["solid"]
    return {"plate": printed["seconds"], "wall": float(wall), "peak_gb": int(kilobytes) / 1e6,
            "faces": printed["faces"], "mb": os.path.getsize(solid) / 1e6}


def cell(result):
    if "timeout" in result:
        return f"> {result['timeout']:.0f} s (stopped)", "", "", ""
    if "error" in result:
        return result["error"], "", "", ""
    return (f"{result['plate']:.1f} s", f"{result['peak_gb']:.2f} GB", f"{result['faces']:,}", f"{result['mb']:.2f} MB")


def main():
    options = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    options.add_argument("cli", help="the rilievo command to measure")
    options.add_argument("--before", help="an earlier rilievo command, measured beside it")
    options.add_argument("--timeout", type=float, default=1800.0, help="seconds after which a run is stopped")
    options.add_argument("--only", nargs="+", help="the cases to run: 'sample' or shared meshes' file names")
    options.add_argument("--resolutions", nargs="+", type=float, default=RESOLUTIONS, help="resolutions in mm")
    args = options.parse_args()
    commands = ([("before", args.before)] if args.before else []) + [("after", args.cli)]
    folder = tempfile.mkdtemp(prefix="rilievo_bench_solids_")
    sample = os.path.join(folder, "skeleton.obj")
    shapes = os.path.join(os.path.dirname(os.path.abspath(args.cli)), "rilievo_shapes")
    subprocess.run([shapes, "skeleton", sample, "--subdivisions", "3"], check=True, capture_output=True)
    print("| model | resolution | made by | the plate stage | peak memory | facets | 3MF |")
    print("|---|---|---|---|---|---|---|")
    for label, name, view, depth, margin in CASES:
        if args.only and (name or "sample") not in args.only:
            continue
        mesh = sample if name is None else os.path.join(SHARED, name)
        if not os.path.exists(mesh):
            print(f"bench_solids: {mesh} not found, {label} skipped", file=sys.stderr)
            continue
        for resolution in args.resolutions:
            for which, cli in commands:
                result = run(cli, mesh, view, depth, margin, resolution, folder, args.timeout)
                print(f"| {label} | {resolution} mm | {which} | " + " | ".join(cell(result)) + " |", flush=True)


if __name__ == "__main__":
    main()
