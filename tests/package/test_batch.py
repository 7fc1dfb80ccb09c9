"""`rilievo-batch` as a user has it: the wheel with its `batch` extra in a fresh venv
(run_wheel_tests.sh PYTHON DIST TAG VENV batch), on meshes made here and a broken file; a local
cluster, a worker killed mid-run, and a scheduler and workers started as processes of their own.

Every wait is bounded by a count of polls, never by the clock.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import psutil
import pytest
from PIL import Image

import rilievo

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from shapes import bumps, two_parts  # noqa: E402

COMMAND = shutil.which("rilievo-batch")
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
FRONT_END = os.path.join(ROOT, "scripts", "batch_reliefs.py")
POLLS = 1200           # at most this many looks, POLL seconds apart, for something to happen
POLL = 0.05


def catalogue(folder, sizes=(10, 14, 18), broken=True):
    """Meshes in every format the engine reads, in subfolders, a text file to leave alone and,
    with `broken`, a file whose face names a vertex it lacks. Their relative paths."""
    made = []
    for index, cells in enumerate(sizes):
        for suffix, mesh in ((".obj", bumps(cells, index)), (".ply", two_parts(cells))):
            relative = os.path.join(f"set{index}", f"{'bumps' if suffix == '.obj' else 'pair'}{cells}{suffix}")
            os.makedirs(folder / f"set{index}", exist_ok=True)
            rilievo.write_mesh(str(folder / relative), *mesh)
            made.append(relative)
    rilievo.write_mesh(str(folder / "flat.off"), *bumps(8))
    rilievo.write_mesh(str(folder / "flat.stl"), *bumps(9))  # flat.off's outputs' names: refused
    rilievo.write_mesh(str(folder / "set0" / "bumps.stl"), *bumps(9))
    made += ["flat.off", "flat.stl", os.path.join("set0", "bumps.stl")]
    (folder / "notes.txt").write_text("not a mesh\n")
    if broken:
        (folder / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
        made.append("broken.obj")
    return sorted(made)


def batch(*arguments, check=None):
    run = subprocess.run([COMMAND, *map(str, arguments)], capture_output=True, text=True)
    if check is not None:
        assert run.returncode == check, run.stderr
    return run


def summary_of(out):
    with open(out / "summary.json") as stream:
        return json.load(stream)


def assert_complete(out, model, preview=True):
    """Every output of a made model is whole: the relief reads back with its input's faces, the
    report records the hash of each file beside it."""
    stem = os.path.splitext(model)[0]
    with open(out / f"{stem}.report.json") as stream:
        report = json.load(stream)
    recorded = report["batch"]["outputs"]
    assert set(recorded) == {"relief"} | ({"preview_front", "preview_side", "preview_angle"} if preview else set())
    for entry in recorded.values():
        path = (out / stem).parent / entry["file"]
        assert subprocess.run(["sha256sum", str(path)], capture_output=True, text=True).stdout.split()[0] == \
            entry["sha256"], path
    vertices, faces = rilievo.read_mesh(str(out / model))
    assert len(vertices) == report["input"]["vertices"] and len(faces) == report["input"]["faces"]
    if preview:
        with Image.open(out / f"{stem}_front.png") as picture:
            picture.load()


def leftovers(out):
    return os.path.exists(out / ".rilievo-batch")


def test_a_local_cluster_of_two_makes_every_relief_and_reports_the_broken_file(tmp_path):
    models = catalogue(tmp_path / "in")
    out = tmp_path / "out"
    run = batch(tmp_path / "in", out, "--workers", "2", "--preview", "--alpha", "0.5", check=1)
    totals = summary_of(out)
    rows = {line["model"]: line for line in totals["models"]}
    assert sorted(rows) == models and totals["slots"] == 2
    assert rows["broken.obj"]["status"] == "failed" and "does not exist" in rows["broken.obj"]["reason"]
    assert rows["flat.stl"]["status"] == "failed" and "overwrite those of 'flat.off'" in rows["flat.stl"]["reason"]
    made = [model for model in models if model not in ("broken.obj", "flat.stl")]
    for model in made:
        assert rows[model]["status"] == "done", rows[model]
        assert rows[model]["vertices"] > 0 and rows[model]["mna_deg"] > 0 and rows[model]["seconds"] > 0
        assert_complete(out, model)
    assert rows["set0/pair10.ply"]["parts"] == 2 * rows["set0/bumps10.obj"]["parts"] > 0
    with open(out / "set1/bumps14.report.json") as stream:
        report = json.load(stream)
    assert report["params"]["alpha"] == 0.5
    # Two models at a time share the cores: each engine takes its half, not every core.
    assert report["solve"]["threads"] == max(1, os.cpu_count() // 2)
    assert totals["done"] == len(made) and totals["failed"] == 2
    assert f"{len(made)} made, 0 skipped (up to date), 2 failed" in run.stderr
    assert "failed broken.obj:" in run.stderr
    csv_lines = (out / "summary.csv").read_text().splitlines()
    assert csv_lines[0].startswith("model,status,reason,vertices") and len(csv_lines) == 1 + len(models)
    with Image.open(out / "contact_sheet.png") as sheet:
        assert sheet.width >= 8 * 200 and sheet.height >= 2 * 200
        assert sheet.getpixel((233, 192)) == (200, 40, 40)  # the failed first: red
    assert not leftovers(out) and not (out / "notes.txt").exists()


def test_a_rerun_skips_everything_and_says_so_and_redoes_only_what_changed(tmp_path):
    models = catalogue(tmp_path / "in", sizes=(10, 12), broken=False)
    os.remove(tmp_path / "in" / "flat.stl")
    models.remove("flat.stl")
    out = tmp_path / "out"
    batch(tmp_path / "in", out, "--workers", "2", check=0)
    files = sorted(p for p in out.rglob("*") if p.is_file() and not p.name.startswith("summary"))
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files}

    # The default spelled out, and threads, which make the same reliefs faster or slower.
    again = batch(tmp_path / "in", out, "--workers", "2", "--alpha", "0.4", "--threads", "2", check=0)
    assert f"0 made, {len(models)} skipped (up to date), 0 failed" in again.stderr
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files} == before
    assert [line["status"] for line in summary_of(out)["models"]] == ["skipped"] * len(models)
    assert all(line["mna_deg"] > 0 for line in summary_of(out)["models"])  # the figures from the reports

    (out / "set1" / "bumps12.obj").write_bytes(b"")  # an output spoiled, another's report gone
    os.remove(out / "set0" / "bumps10.report.json")
    partly = batch(tmp_path / "in", out, "--workers", "2", check=0)
    assert f"2 made, {len(models) - 2} skipped" in partly.stderr
    rows = {line["model"]: line["status"] for line in summary_of(out)["models"]}
    assert rows["set1/bumps12.obj"] == rows["set0/bumps10.obj"] == "done"
    assert_complete(out, "set1/bumps12.obj", preview=False)

    changed = batch(tmp_path / "in", out, "--workers", "2", "--alpha", "0.3", check=0)
    assert f"{len(models)} made, 0 skipped" in changed.stderr
    with open(out / "flat.report.json") as stream:
        assert json.load(stream)["params"]["alpha"] == 0.3


def reliefs_under(process):
    """The `rilievo` engines making a relief (not the command's own check of its options, nor an
    inspection's dry run) among a process's descendants, each with the model it reads. A process
    seen as it starts or ends has no arguments yet or any more, and is left for the next look."""
    engine = str(rilievo.cli_path())
    found = []
    for child in process.children(recursive=True):
        try:
            arguments = child.cmdline()
            if (child.exe() == engine and child.ppid() != process.pid and len(arguments) > 1
                    and "--dry-run" not in arguments):
                found.append((child, os.path.basename(arguments[1])))
        except psutil.Error:
            continue
    return found


def test_a_worker_killed_mid_run_costs_only_its_tasks_and_leaves_every_output_complete(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    models = []
    for index in range(6):
        rilievo.write_mesh(str(folder / f"m{index}.obj"), *bumps(70 + 4 * index, index))
        models.append(f"m{index}.obj")
    out = tmp_path / "out"
    job = subprocess.Popen([COMMAND, str(folder), str(out), "--workers", "2", "--preview"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        parent = psutil.Process(job.pid)
        for _ in range(POLLS):
            try:
                # Stopped before the worker is killed, so the kill lands while this engine is at work.
                engine, cut_short = next(iter(reliefs_under(parent)), (None, None))
                if engine is not None:
                    engine.suspend()
                    worker = engine.parent()
                    break
            except psutil.NoSuchProcess:  # it ended between the look and the stop
                pass
            time.sleep(POLL)
        else:
            pytest.fail("no engine making a relief was seen")
        killed_at = time.time()
        worker.send_signal(signal.SIGKILL)
        _, stderr = job.communicate(timeout=600)
    finally:
        if job.poll() is None:
            job.kill()
            job.wait()
    assert job.returncode == 0, stderr
    assert not engine.is_running() or engine.status() == psutil.STATUS_ZOMBIE  # it went with its worker
    rows = summary_of(out)["models"]
    assert [line["status"] for line in rows] == ["done"] * len(models), rows
    assert next(line for line in rows if line["model"] == cut_short)["started"] > killed_at  # made again
    for model in models:
        assert_complete(out, model)
    assert not leftovers(out)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["summary.json", "summary.csv", "contact_sheet.png"] +
        [f"m{i}{end}" for i in range(6) for end in (".obj", ".report.json", "_front.png", "_side.png", "_angle.png")])


def test_models_claim_the_engines_memory_estimate_from_the_local_cluster(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for index in range(4):  # 2·41² = 3362 vertices: about 84 MB each by the engine's estimate
        rilievo.write_mesh(str(folder / f"small{index}.obj"), *bumps(40, index))
    rilievo.write_mesh(str(folder / "large.obj"), *bumps(80))  # 13122 vertices: about 152 MB
    out = tmp_path / "out"
    run = batch(folder, out, "--workers", "2", "--memory-gb", "0.15", check=1)
    rows = {line["model"]: line for line in summary_of(out)["models"]}
    assert rows["large.obj"]["status"] == "failed", rows["large.obj"]
    assert "more than the 0.15 GB the largest worker offers" in rows["large.obj"]["reason"]
    small = sorted((rows[f"small{i}.obj"]["started"], rows[f"small{i}.obj"]["ended"]) for i in range(4))
    assert all(line["status"] == "done" for name, line in rows.items() if name != "large.obj")
    # Two slots, but memory for one at a time: no model started before the one before it ended.
    assert all(after[0] >= before[1] for before, after in zip(small, small[1:])), small
    assert "failed large.obj" in run.stderr


def test_the_options_are_the_parameter_tables(tmp_path):
    text = batch("--help", check=0).stdout
    for parameter in rilievo.parameters():
        flag = parameter["cli"]
        if parameter["kind"] == "switch" and parameter["default"]:
            flag = "--no-" + flag[2:]
        assert flag in text, flag
        if parameter["default"] is not None and parameter["kind"] in ("number", "integer"):
            assert f"(default: {parameter['default']:g})" in " ".join(text.split()), parameter["name"]


def test_bad_arguments_are_refused_in_one_line_and_nothing_is_written(tmp_path):
    catalogue(tmp_path / "in", sizes=(6,), broken=False)
    out = tmp_path / "out"
    for arguments, reason in (
            ((tmp_path / "missing", out), "is not a folder"),
            ((tmp_path / "in", tmp_path / "in"), "OUT must be another folder than IN"),
            ((tmp_path / "in", out, "--alpha", "2"), r"alpha must be in (0, 1]"),
            ((tmp_path / "in", out, "--solid"), "a solid needs a base plate: give --base-mm"),
            ((tmp_path / "in", out, "--up", "0", "0", "-1"), "parallel"),
            ((tmp_path / "in", out, "--grid", "x"), "invalid whole number value"),
            ((tmp_path / "in", out, "--workers", "0"), "--workers must be at least 1")):
        run = batch(*arguments, check=2)
        assert run.stderr.strip().splitlines()[-1].startswith("rilievo-batch: error: ") and reason in run.stderr, \
            (arguments, run.stderr)
    assert not out.exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    run = batch(empty, out, check=2)
    assert "no mesh files" in run.stderr.strip().splitlines()[-1] and not out.exists()


def test_a_scheduler_and_workers_started_as_processes_of_their_own(tmp_path):
    models = catalogue(tmp_path / "in", sizes=(10, 16), broken=True)
    out = tmp_path / "out"
    scheduler_file = tmp_path / "scheduler.json"
    bin_folder = os.path.dirname(sys.executable)
    started = [subprocess.Popen([os.path.join(bin_folder, "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                 "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(POLLS):
            if scheduler_file.exists() and scheduler_file.stat().st_size > 0:
                break
            time.sleep(POLL)
        with open(scheduler_file) as stream:
            address = json.load(stream)["address"]
        for _ in range(2):
            started.append(subprocess.Popen(
                [os.path.join(bin_folder, "dask"), "worker", "--scheduler-file", str(scheduler_file),
                 "--host", "127.0.0.1", "--nthreads", "1", "--no-dashboard", "--resources", "memory=4e9"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        run = batch(tmp_path / "in", out, "--scheduler", address, "--preview", check=1)
        totals = summary_of(out)
        assert totals["slots"] == 2 and totals["failed"] == 2 and totals["done"] == len(models) - 2
        assert "offer no 'memory' resource" not in run.stderr
        for line in totals["models"]:
            if line["status"] == "done":
                assert_complete(out, line["model"])
        assert (out / "contact_sheet.png").stat().st_size > 0
        again = batch(tmp_path / "in", out, "--scheduler", address, "--preview", check=1)
        assert f"0 made, {len(models) - 2} skipped (up to date), 2 failed" in again.stderr
    finally:
        for process in reversed(started):
            process.terminate()
        for process in started:
            try:
                process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def blender(tmp_path, *arguments):
    """Debian's Blender 3.4, headless in a clean user folder, as tests/blender/run_headless.sh runs it
    (its embedded Python is the system's: no venv of ours on its path)."""
    program = shutil.which("blender", path="/usr/bin:/bin")
    assert program, "no blender: scripts/deps.sh installs Debian's Blender 3.4"
    environment = {key: value for key, value in os.environ.items() if not key.startswith(("PYENV", "VIRTUAL_ENV"))}
    environment.update(PATH="/usr/local/bin:/usr/bin:/bin", BLENDER_USER_SCRIPTS=str(tmp_path / "user" / "scripts"),
                       BLENDER_USER_CONFIG=str(tmp_path / "user" / "config"))
    return subprocess.run([program, "-b", "--factory-startup", *map(str, arguments)], capture_output=True, text=True,
                          env=environment)


def blend_objects(tmp_path, blend):
    """(name, vertex count) of each mesh object in a .blend file, as Blender reads it."""
    run = blender(tmp_path, blend, "--python-expr",
                  "import bpy; print('OBJECTS', sorted((o.name, len(o.data.vertices)) for o in bpy.data.objects "
                  "if o.type == 'MESH'))")
    line = next(line for line in run.stdout.splitlines() if line.startswith("OBJECTS "))
    return dict(eval(line[len("OBJECTS "):]))


def test_blender_makes_a_folder_into_blend_files_through_rilievo_batch(tmp_path):
    folder = tmp_path / "in"
    (folder / "sub").mkdir(parents=True)
    rilievo.write_mesh(str(folder / "one.obj"), *bumps(12))
    rilievo.write_mesh(str(folder / "sub" / "two.ply"), *two_parts(8))
    out = tmp_path / "out"
    run = blender(tmp_path, "--python-exit-code", "1", "--python", FRONT_END, "--", folder, out, "--blend",
                  "--command", COMMAND, "--workers", "2", "--alpha", "0.3")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "2 made, 0 skipped" in run.stderr
    for model, vertices in (("one", 2 * 13 ** 2), ("sub/two", 4 * 9 ** 2)):
        assert_complete(out, model + (".obj" if model == "one" else ".ply"), preview=False)
        objects = blend_objects(tmp_path, out / f"{model}.blend")
        name = os.path.basename(model)
        assert set(objects) == {name, name + "_relief"} and objects[name] == objects[name + "_relief"] == vertices


def test_blender_makes_the_selected_objects_reliefs_in_their_place(tmp_path):
    out = tmp_path / "out"
    run = blender(tmp_path, os.path.join(ROOT, "blend_samples", "suzanne.blend"), "--python-exit-code", "1",
                  "--python", FRONT_END, "--", "--selected", out, "--blend", "--command", COMMAND, "--preview")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 made, 0 skipped" in run.stderr and "Suzanne -> Suzanne_relief" in run.stdout
    with open(out / "Suzanne.report.json") as stream:
        report = json.load(stream)
    assert report["params"]["view"] == [0.0, 1.0, 0.0] and report["params"]["frame"] == "input"
    objects = blend_objects(tmp_path, out / "suzanne_reliefs.blend")
    assert objects["Suzanne_relief"] == objects["Suzanne"] == report["input"]["vertices"]
    again = blender(tmp_path, os.path.join(ROOT, "blend_samples", "suzanne.blend"), "--python-exit-code", "1",
                    "--python", FRONT_END, "--", "--selected", out, "--command", COMMAND, "--preview")
    assert again.returncode == 0 and "0 made, 1 skipped (up to date)" in again.stderr, again.stderr


if COMMAND is None:
    pytest.fail("rilievo-batch is not on the PATH: run_wheel_tests.sh installs the wheel with its batch extra",
                pytrace=False)
