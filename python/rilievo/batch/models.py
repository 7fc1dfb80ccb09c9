"""One model's work, as a Dask worker runs it: inspect (content hash, up to date?, the engine's
memory estimate) and make (the `rilievo` command into a staging folder, then every file renamed
into place, the report last). Plain functions of picklable values: a worker needs only the wheel.
"""
import ctypes
import hashlib
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass

from .._cli import cli_path

# The formats the engine reads (docs/cli.md).
MESH_SUFFIXES = (".obj", ".ply", ".off", ".stl")
# Inside OUT, so a rename into place never crosses a filesystem; removed when a run ends.
STAGING = ".rilievo-batch"
PREVIEWS = ("front", "side", "angle")


@dataclass(frozen=True)
class Job:
    """What every model of a run shares: the folders, the command's options and what to write."""

    source: str                 # IN, absolute
    target: str                 # OUT, absolute
    arguments: tuple            # the `rilievo` command's parameter options, as given
    settings: str               # every parameter's value (defaults filled in), canonical JSON
    preview: bool = False
    solid: bool = False
    height_map: bool = False


def find_models(source, target):
    """Every mesh file under `source` (relative paths, sorted), leaving out `target` when it lies inside."""
    found = []
    skip = os.path.realpath(target)
    for folder, subfolders, files in os.walk(source):
        subfolders[:] = sorted(d for d in subfolders if os.path.realpath(os.path.join(folder, d)) != skip)
        for name in files:
            if os.path.splitext(name)[1].lower() in MESH_SUFFIXES:
                found.append(os.path.relpath(os.path.join(folder, name), source))
    return sorted(found)


def outputs(job, model):
    """The files a model's run leaves in OUT, by kind: its relief (the input's name), report and extras."""
    base = os.path.join(job.target, os.path.splitext(model)[0])
    files = {"relief": os.path.join(job.target, model)}
    if job.preview:
        files.update({f"preview_{view}": f"{base}_{view}.png" for view in PREVIEWS})
    if job.solid:
        files["solid"] = base + ".solid.stl"
    if job.height_map:
        files["height_map"] = base + ".height.png"
    files["report"] = base + ".report.json"
    return files


def file_sha256(path):
    """The SHA-256 of a file's bytes, read in blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def content_key(job, model, input_sha256):
    """What a model's result depends on: the input's bytes, the engine, every parameter and the
    files asked for."""
    from .. import __version__
    identity = {"input": input_sha256, "engine": __version__, "settings": json.loads(job.settings),
                "outputs": sorted(outputs(job, model))}
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()


def kept_report(job, model, key):
    """The report of an earlier run when it made this model from the same inputs and every output
    it recorded is still there, byte for byte; else None."""
    files = outputs(job, model)
    try:
        with open(files["report"]) as stream:
            report = json.load(stream)
        recorded = report["batch"]
        if recorded["key"] != key or set(recorded["outputs"]) != set(files) - {"report"}:
            return None
        for kind, entry in recorded["outputs"].items():
            if file_sha256(files[kind]) != entry["sha256"]:
                return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return report


def _engine_reason(run):
    """The one-line reason a `rilievo` run gave for failing."""
    if run.returncode < 0:
        name = signal.Signals(-run.returncode).name
        return f"the engine process was killed by {name}" + (" (out of memory?)" if name == "SIGKILL" else "")
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    for line in reversed(lines):
        if line.startswith("rilievo: error: "):
            return line[len("rilievo: error: "):]
    return lines[-1] if lines else f"the engine exited with code {run.returncode}"


# Looked up once, here: between fork and exec in a worker with several threads the child may only
# make the call (loading a library there can deadlock on a lock another thread held).
_PRCTL = ctypes.CDLL(None, use_errno=True).prctl


def _die_with_parent():
    # An engine whose worker was killed would run on unseen and use a core and memory the
    # retried task counts on: the kernel ends it with its parent.
    _PRCTL(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG


def _engine(arguments):
    return subprocess.run([str(cli_path()), *arguments], capture_output=True, text=True,
                          preexec_fn=_die_with_parent)


def inspect(job, model):
    """A model before its run: {"status": "skipped", "report"} when it is up to date,
    {"status": "failed", "reason"} when the engine cannot read it, else
    {"status": "ready", "key", "estimate"} with the engine's memory and time estimate."""
    path = os.path.join(job.source, model)
    try:
        key = content_key(job, model, file_sha256(path))
    except OSError as error:
        return {"status": "failed", "reason": f"cannot read '{model}': {error.strerror}"}
    report = kept_report(job, model, key)
    if report is not None:
        return {"status": "skipped", "key": key, "report": report}
    run = _engine(["--dry-run", path, outputs(job, model)["relief"], *job.arguments])
    if run.returncode != 0:
        return {"status": "failed", "key": key, "reason": _engine_reason(run)}
    return {"status": "ready", "key": key, "estimate": json.loads(run.stdout)["estimate"]}


def make(job, model, key):
    """A model's relief and everything asked for, each file complete or absent: the engine writes
    into a staging folder, then the old report goes, the new files are renamed into place and the
    report, with the key and every output's hash, comes last. {"status": "done", "report"} or
    {"status": "failed", "reason"}, each with the engine's start and end (seconds since the epoch)."""
    started = time.time()
    result = _make(job, model, key)
    return {**result, "started": started, "ended": time.time()}


def _make(job, model, key):
    files = outputs(job, model)
    staging_root = os.path.join(job.target, STAGING)
    os.makedirs(staging_root, exist_ok=True)
    staging = tempfile.mkdtemp(dir=staging_root)
    try:
        staged = {kind: os.path.join(staging, kind + os.path.splitext(path)[1]) for kind, path in files.items()}
        arguments = [os.path.join(job.source, model), staged["relief"], "--quiet", "--report", staged["report"],
                     *job.arguments]
        if job.preview:
            arguments += ["--preview", os.path.join(staging, "preview")]  # preview_<view>.png, as staged
        if job.solid:
            arguments += ["--solid", staged["solid"]]
        if job.height_map:
            arguments += ["--height-map", staged["height_map"]]
        run = _engine(arguments)
        if run.returncode != 0:
            return {"status": "failed", "reason": _engine_reason(run)}
        with open(staged["report"]) as stream:
            report = json.load(stream)
        report_folder = os.path.dirname(files["report"])
        report["batch"] = {"key": key, "input": model, "outputs": {
            kind: {"file": os.path.relpath(files[kind], report_folder), "sha256": file_sha256(staged[kind])}
            for kind in files if kind != "report"}}
        with open(staged["report"], "w") as stream:
            json.dump(report, stream, indent=2)
            stream.write("\n")
        os.makedirs(report_folder, exist_ok=True)
        if os.path.exists(files["report"]):
            os.remove(files["report"])
        for kind, path in files.items():
            os.makedirs(os.path.dirname(path), exist_ok=True)
            if kind != "report":
                os.replace(staged[kind], path)
        os.replace(staged["report"], files["report"])
        return {"status": "done", "report": report}
    except OSError as error:
        return {"status": "failed", "reason": f"writing the results: {error}"}
    finally:
        shutil.rmtree(staging, ignore_errors=True)
