#!/usr/bin/env python3
"""Quality table: the method and every baseline on a set of meshes, at alpha = 0.7 and 0.35.

Drives the rilievo CLI (one process per run, reports read back as JSON) and writes a Markdown
table with the paper's Table 1 as reference rows, then checks what the method must show against
compress (issue 16: mNA within 0.5 degrees or better, depth at least 0.9 of compress's,
front_visible_kept at least 0.995, nothing cut, every piece seen from the back attached at four
points at least, no spike) and the parts kept together, and counts how it does against ams
(appearance-mimicking surfaces at the same height, issue 26). The method runs with the cotangent and
with the intrinsic Laplacian; on models of one part also with --hidden-depth 1 (as before issue 26),
and on models of several at the paper's t = 0.7 (the default leaves t to the run); the checks are
the default's. Standard library only.

    tests/eval/quality_table.py --cli build/rilievo --shapes build/rilievo_shapes --out docs/quality.md

Into a file with a quality-table:begin and a quality-table:end comment line (docs/quality.md),
the table replaces what is between them and the prose around it stays; any other file gets the
table alone.
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
METHODS = ["paper", "compress", "laplacian", "attach-only", "ams"]
NO_CONNECT = "paper --no-connect"  # multi-part meshes only: the breakage of the paper's Fig. 2(c)
INTRINSIC = "paper --laplacian intrinsic"  # the intrinsic Delaunay Laplacian in place of the cotangent one
PAPER_T = "paper --t 0.7"  # multi-part meshes only: the paper's t, which a model of several parts may not keep
PAPER_HIDDEN = "paper --hidden-depth 1"  # every face compressed alike: the method before issue 26
ALPHAS = [0.7, 0.35]
# The paper's Table 1 (its own model, which we do not have): mNA and normal-map PSNR.
PAPER_ROWS = [
    ("paper, Table 1: [1] Fig. 15(b)", "no compression", 11.35, 29.65),
    ("paper, Table 1: ours Fig. 15(c)", 0.7, 10.94, 30.00),
    ("paper, Table 1: [1] Fig. 15(d)", 0.5, 25.10, 25.32),
    ("paper, Table 1: ours Fig. 15(e)", 0.35, 22.29, 26.04),
]
BEGIN, END = "<!-- quality-table:begin -->", "<!-- quality-table:end -->"
GENERATED = {"figure": ([0, 0, -1], "multi_part"), "skeleton": ([0, 0, -1], "multi_part"),
             "blob": ([0, 0, -1], "single_part")}


def methods_for(kind):
    # A model of several parts keeps the hidden depth of 1 by default: its PAPER_HIDDEN rows would be its paper rows.
    return METHODS + [INTRINSIC] + ([PAPER_T, NO_CONNECT] if kind != "single_part" else [PAPER_HIDDEN])


def run_one(cli, mesh, view, method, alpha, workdir):
    tag = f"{os.path.basename(mesh)}-{method}-{alpha}".replace("/", "_").replace(" ", "_")
    report = os.path.join(workdir, tag + ".json")
    output = os.path.join(workdir, tag + ".ply")
    method_args = ["--method", *method.split()]  # a variant is the method's name and its flags
    command = [cli, mesh, output, "--quiet", "--report", report, *method_args,
               "--alpha", str(alpha), "--view", *map(str, view)]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()}")
    with open(report) as file:
        data = json.load(file)
    os.remove(report)
    os.remove(output)
    return data


def collect(cli, meshes, jobs, workdir):
    """meshes: list of (name, path, view, kind) -> dict (name, method, alpha) -> report."""
    futures = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        for name, path, view, kind in meshes:
            for method in methods_for(kind):
                for alpha in ALPHAS:
                    futures[pool.submit(run_one, cli, path, view, method, alpha, workdir)] = (name, method, alpha)
        return {futures[f]: f.result() for f in concurrent.futures.as_completed(futures)}


def table(meshes, results):
    lines = ["| mesh | vertices | parts | α | method | mNA (°) | PSNR (dB) | front visible kept | front cut "
             "| depth ratio | attaching | pieces seen from the back / short | connection stretch (ε) | spikes | seconds |",
             "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, _, _, kind in meshes:
        for alpha in ALPHAS:
            for method in methods_for(kind):
                r = results[(name, method, alpha)]
                q = r["quality"]
                lines.append(
                    f"| {name} | {r['input']['vertices']} | {r['input']['parts']} | {alpha} | {method} "
                    f"| {q['mna_deg']:.2f} | {q['normal_psnr_db']:.2f} | {q['front_visible_kept']:.4f} "
                    f"| {q['front_cut']:.4f} | {q['depth_ratio']:.3f} | {len(r['handles']['attaching'])} "
                    f"| {r['parts'].get('pieces_seen_from_back', 0)} / {r['parts'].get('pieces_short', 0)} "
                    f"| {q['connection_stretch']:.2f} | {q['spikes']} | {r['seconds']['total']:.2f} |")
    for label, alpha, mna, psnr in PAPER_ROWS:
        lines.append(f"| {label} | 23k | | {alpha} | | {mna:.2f} | {psnr:.2f} | | | | | | | | |")
    return "\n".join(lines) + "\n"


def checks(meshes, results):
    """What the method must show against compress (issue 16); returns (passed, failed, summary)."""
    passed, failed = [], []
    tally = {"mna": 0, "depth": 0, "kept": 0, "cut": 0, "attached": 0, "spikes": 0, "runs": 0,
             "ams_mna": 0, "ams_kept": 0, "before_ams_mna": 0, "before_kept": 0, "gain": 0.0, "worse": 0,
             "better": 0}

    def check(ok, text):
        (passed if ok else failed).append(("ok    " if ok else "LOSES ") + text)
        return ok

    for name, _, _, kind in meshes:
        for a in ALPHAS:
            paper = results[(name, "paper", a)]
            compress = results[(name, "compress", a)]["quality"]
            q = paper["quality"]
            gap = q["mna_deg"] - compress["mna_deg"]
            depth = q["depth_ratio"] / compress["depth_ratio"] if compress["depth_ratio"] > 0 else 0.0
            parts = paper["parts"]
            tally["runs"] += 1
            # Against appearance-mimicking surfaces at the same height (issue 26): counted, not checked.
            ams = results[(name, "ams", a)]["quality"]
            tally["ams_mna"] += q["mna_deg"] <= ams["mna_deg"] + 0.5
            tally["ams_kept"] += ams["front_visible_kept"] >= 0.995
            before = results.get((name, PAPER_HIDDEN, a), paper)["quality"]
            change = q["mna_deg"] - before["mna_deg"]
            tally["before_ams_mna"] += before["mna_deg"] <= ams["mna_deg"] + 0.5
            tally["before_kept"] += before["front_visible_kept"] >= 0.995
            tally["gain"] += change
            tally["worse"] += change > 0.5
            tally["better"] += change < -0.5
            tally["mna"] += check(gap <= 0.5, f"{name} α={a}: mNA {q['mna_deg']:.2f} within 0.5° of compress "
                                              f"{compress['mna_deg']:.2f} or better ({gap:+.2f}°)")
            tally["depth"] += check(depth >= 0.9, f"{name} α={a}: depth {depth:.3f} of compress's (at least 0.9)")
            tally["kept"] += check(q["front_visible_kept"] >= 0.995,
                                   f"{name} α={a}: front_visible_kept {q['front_visible_kept']:.4f} (at least 0.995)")
            tally["cut"] += check(q["front_cut"] == 0, f"{name} α={a}: front_cut {q['front_cut']:.4f} (0)")
            tally["spikes"] += check(q["spikes"] == 0, f"{name} α={a}: {q['spikes']} spikes (0)")
            tally["attached"] += check(
                parts.get("pieces_short", 0) == 0,
                f"{name} α={a}: {parts.get('pieces_seen_from_back', 0)} pieces seen from the back, "
                f"{parts.get('pieces_short', 0)} with fewer than 4 attaching points ({len(paper['handles']['attaching'])} in all)")
        if kind != "single_part":
            joined = results[(name, "paper", 0.7)]["quality"]["connection_stretch"]
            apart = results[(name, NO_CONNECT, 0.7)]["quality"]["connection_stretch"]
            check(joined <= 1.05, f"{name} α=0.7: touching parts stay within ε (stretch {joined:.2f}; "
                                  f"{apart:.2f} without connection handles)")
    n = tally["runs"]
    summary = (f"Of {n} runs ({n // len(ALPHAS)} meshes × α = {', '.join(map(str, ALPHAS))}): mNA within 0.5° of "
               f"compress or better {tally['mna']} ({100 * tally['mna'] / n:.0f} %); depth at least 0.9 of "
               f"compress's {tally['depth']}; front_visible_kept ≥ 0.995 {tally['kept']}; front cut 0 "
               f"{tally['cut']}; every piece seen from the back with ≥ 4 attaching points {tally['attached']}; "
               f"no spike {tally['spikes']}. Against ams at the same height: the method's mNA within 0.5° of "
               f"ams's or better {tally['ams_mna']} ({100 * tally['ams_mna'] / n:.0f} %); ams keeps ≥ 0.995 of "
               f"what the viewer saw on {tally['ams_kept']}. Against `{PAPER_HIDDEN}` (every face compressed "
               f"alike, as before issue 26): mNA {tally['gain']:+.2f}° in all, {tally['gain'] / n:+.2f}° a run "
               f"(better by more than 0.5° on {tally['better']}, worse on {tally['worse']}); it was within 0.5° of "
               f"ams's or better on {tally['before_ams_mna']} and kept ≥ 0.995 on {tally['before_kept']}.")
    return passed, failed, summary


def write_table(path, markdown):
    """The table between the file's markers when it has them, else the whole file."""
    try:
        with open(path, encoding="utf-8") as file:
            text = file.read()
    except FileNotFoundError:
        text = ""
    begin, end = text.find(BEGIN), text.find(END)
    if begin >= 0 or end >= 0:
        if text.count(BEGIN) != 1 or text.count(END) != 1 or end < begin:
            raise SystemExit(f"quality_table: {path} needs one {BEGIN} line and, after it, one {END} line")
        markdown = text[:begin + len(BEGIN)] + "\n\n" + markdown + "\n" + text[end:]
    with open(path, "w", encoding="utf-8") as file:
        file.write(markdown)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", required=True, help="the rilievo executable")
    parser.add_argument("--shapes", help="the rilievo_shapes executable: adds the generated samples")
    parser.add_argument("--meshes", default=os.path.join(HERE, "..", "..", "..", "shared", "meshes"))
    parser.add_argument("--views", default=os.path.join(HERE, "..", "data", "shared_views.json"))
    parser.add_argument("--only", nargs="*", help="mesh file names to keep")
    parser.add_argument("--no-shared", action="store_true", help="the generated samples only (a quick run)")
    parser.add_argument("--out", help="write the Markdown here, between the markers when the file has "
                                      "them (docs/quality.md; default: stdout)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--strict", action="store_true", help="exit 1 when a check loses")
    args = parser.parse_args()

    with open(args.views) as file:
        views = json.load(file)
    with tempfile.TemporaryDirectory() as workdir:
        meshes = []
        if args.shapes:
            for shape, (view, kind) in GENERATED.items():
                path = os.path.join(workdir, shape + ".obj")
                subprocess.run([args.shapes, shape, path, "--subdivisions", "3"], check=True, capture_output=True)
                meshes.append((shape + " (generated)", path, view, kind))
        if args.no_shared:
            pass  # the generated samples alone
        elif os.path.isdir(args.meshes):
            for kind in ("single_part", "multi_part", "hard_surface"):
                for file_name, view in views[kind].items():
                    if args.only and file_name not in args.only:
                        continue
                    path = os.path.join(args.meshes, file_name)
                    if os.path.exists(path):
                        meshes.append((file_name, path, view, kind))
        else:
            print(f"quality_table: {args.meshes} absent; only generated meshes", file=sys.stderr)
        if not meshes:
            print("quality_table: no meshes to evaluate", file=sys.stderr)
            return 2
        results = collect(args.cli, meshes, args.jobs, workdir)

    markdown = table(meshes, results)
    passed, failed, summary = checks(meshes, results)
    markdown += "\n" + summary + "\n\n" + "\n".join(f"- {line}" for line in failed + passed) + "\n"
    if args.out:
        write_table(args.out, markdown)
    else:
        sys.stdout.write(markdown)
    print(f"quality_table: {summary} {len(passed)} checks passed, {len(failed)} lose", file=sys.stderr)
    return 1 if args.strict and failed else 0


if __name__ == "__main__":
    sys.exit(main())
