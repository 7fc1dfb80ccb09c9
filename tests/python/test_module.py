"""The _rilievo module's contract: NumPy in and out, the CLI's errors as ValueError, the kept
factorization, and the GIL released while the engine works.

RILIEVO_MODULE_DIR=build/addon/rilievo python -m pytest tests/python   (the build tree's module)
python -m pytest tests/python                                          (an installed wheel's)
"""
import locale
import os
import re
import sys
import threading

import numpy as np
import pytest

if os.environ.get("RILIEVO_MODULE_DIR"):
    sys.path.insert(0, os.environ["RILIEVO_MODULE_DIR"])
    import _rilievo  # noqa: E402
else:
    from rilievo import _rilievo  # noqa: E402

from shapes import bumps  # noqa: E402


def test_relief_arrays_and_report():
    vertices, faces = bumps()
    relief = _rilievo.make_relief(vertices, faces, alpha=0.5)
    assert relief["vertices"].shape == vertices.shape and relief["vertices"].dtype == np.float64
    assert relief["located"].shape == vertices.shape
    assert relief["depth"].shape == (len(vertices),)
    assert np.allclose(relief["vertices"][:, 2], relief["depth"])
    for name in ("back", "attaching", "connection"):
        assert relief["handles"][name].dtype == np.int32
    report = relief["report"]
    assert report["input"]["vertices"] == len(vertices)
    assert report["params"]["alpha"] == 0.5
    assert report["quality"]["front_cut"] == 0.0
    assert 1 <= report["solve"]["threads"] <= len(os.sched_getaffinity(0))  # the cores free
    one = _rilievo.make_relief(vertices, faces, alpha=0.5, threads=1)
    assert one["report"]["solve"]["threads"] == 1
    assert np.abs(one["vertices"] - relief["vertices"]).max() < 1e-9


def test_several_meshes_seen_from_an_eye_make_one_relief():
    vertices, faces = bumps()
    moved = vertices + np.array([np.ptp(vertices[:, 0]) * 1.2, 0.0, -0.3])
    eye = (0.3, 0.2, 6.0)
    scene = _rilievo.make_relief([(vertices, faces), (moved, faces.astype(np.int32))], eye=eye, alpha=0.4, threads=1,
                                 frame="input")
    assert [part.shape for part in scene["meshes"]] == [vertices.shape, moved.shape]
    assert np.array_equal(np.concatenate(scene["meshes"]), scene["vertices"])
    joined = _rilievo.make_relief(np.concatenate([vertices, moved]), np.concatenate([faces, faces + len(vertices)]),
                                  eye=eye, alpha=0.4, threads=1, frame="input")
    assert np.abs(joined["vertices"] - scene["vertices"]).max() < 1e-12
    assert scene["report"]["frame"] == {"projection": "perspective", "eye": list(eye)}
    # On its ray from the eye: the relief vertex and the input's in one direction from it.
    model = np.concatenate([vertices, moved]) - eye
    made = scene["vertices"] - eye
    sine = np.linalg.norm(np.cross(model / np.linalg.norm(model, axis=1)[:, None],
                                   made / np.linalg.norm(made, axis=1)[:, None]), axis=1)
    assert sine.max() < 1e-12
    with pytest.raises(ValueError, match="in front of the eye"):
        _rilievo.make_relief([(vertices, faces)], eye=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="at least one"):
        _rilievo.make_relief([])


def test_faces_as_int32_and_handles_given():
    vertices, faces = bumps(20)
    first = _rilievo.make_relief(vertices, faces.astype(np.int32))
    attaching = first["handles"]["attaching"].tolist()[:1] + [0]
    second = _rilievo.make_relief(vertices, faces, {"attaching": attaching})
    assert sorted(second["handles"]["attaching"].tolist()) == sorted(attaching)
    assert np.allclose(second["vertices"][attaching, 2], 0.0, atol=1e-9)


@pytest.mark.parametrize("change, message", [
    ({"alpha": 2.0}, "alpha must be in (0, 1]"),
    ({"t": -1.0}, "t must be in [0, 1]"),
    ({"grid": 0}, "grid N must be in [1, 1000]"),
    ({"threads": -1}, "the threads must be in [0, 1024]"),
    ({"view": (0, 0, 0)}, "view vector must be finite and non-zero"),
    ({"method": "magic"}, "unknown method 'magic'"),
    ({"colour": 1}, "unknown parameter 'colour'"),
])
def test_bad_parameters_raise_value_error_with_the_cli_message(change, message):
    vertices, faces = bumps(10)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        _rilievo.make_relief(vertices, faces, **change)


def test_bad_meshes_raise_value_error():
    vertices, faces = bumps(10)
    broken = vertices.copy()
    broken[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        _rilievo.make_relief(broken, faces)
    with pytest.raises(ValueError, match="shape"):
        _rilievo.make_relief(vertices[:, :2], faces)
    with pytest.raises(ValueError, match="does not exist"):
        _rilievo.make_relief(vertices, faces + len(vertices))
    with pytest.raises(ValueError, match="no faces"):
        _rilievo.make_relief(vertices, np.zeros((0, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="does not exist"):
        _rilievo.make_relief(vertices, faces, {"attaching": [len(vertices)]})


def like_a_fresh_run(resolved, fresh):
    """A re-solve's depth fit starts from the last compression: it ends within the search's
    tolerance of a fresh run's, at the same height."""
    height = fresh["depth"].max()
    assert abs(resolved["depth"].max() - height) <= 1e-9 * height
    assert abs(resolved["report"]["solve"]["compression"] - fresh["report"]["solve"]["compression"]) \
        <= 0.02 * fresh["report"]["solve"]["compression"]
    assert np.abs(resolved["depth"] - fresh["depth"]).max() <= 0.02 * height
    return True


def test_solver_resolves_beta_like_a_fresh_run():
    vertices, faces = bumps(30)
    solver = _rilievo.ReliefSolver(vertices, faces)
    factored = solver.factorizations
    last = solver.relief()["report"]["solve"]["compression"]
    again = solver.resolve_beta(3.0)
    assert abs(again["report"]["solve"]["depth_fit_start"] - last) <= 1e-12
    assert like_a_fresh_run(again, _rilievo.make_relief(vertices, faces, beta=3.0))
    assert solver.factorizations <= factored + again["report"]["solve"]["guard_rounds"]


def test_solver_resolves_alpha_with_the_same_handles():
    vertices, faces = bumps(30)
    solver = _rilievo.ReliefSolver(vertices, faces)
    handles = {name: ids.tolist() for name, ids in solver.relief()["handles"].items()}
    flatter = solver.resolve_alpha(0.25)
    assert like_a_fresh_run(flatter, _rilievo.make_relief(vertices, faces, handles, alpha=0.25))
    with pytest.raises(ValueError, match="alpha"):
        solver.resolve_alpha(1.5)


def test_a_live_resolve_leaves_quality_for_later():
    vertices, faces = bumps(30)
    solver = _rilievo.ReliefSolver(vertices, faces)
    measured = solver.resolve_alpha(0.3)["report"]["quality"]
    quick = solver.resolve_alpha(0.3, measure=False)
    assert not quick["report"]["quality"]["measured"] and quick["report"]["quality"]["mna_deg"] == 0.0
    assert "quality" not in quick["report"]["seconds"]
    later = solver.measure_quality()
    assert later["report"]["quality"] == measured
    assert np.array_equal(later["depth"], quick["depth"])


def test_solver_resolves_edited_handles_like_a_fresh_run():
    vertices, faces = bumps(40)
    solver = _rilievo.ReliefSolver(vertices, faces)
    handles = {name: ids.tolist() for name, ids in solver.relief()["handles"].items()}
    deepest = np.argsort(vertices[:, 2])
    taken = set().union(*handles.values())
    handles["back"] = sorted(set(handles["back"][3:]) | {int(v) for v in deepest[:40:4] if int(v) not in taken})
    made_at = solver.relief()["report"]["solve"]["compression"]
    edited = solver.resolve_handles(handles)
    assert edited["handles"]["back"].tolist() == handles["back"]
    # The edit's depth fit starts where the relief it edits was made; from there, a fresh run
    # makes the same relief, and from α (its handles alone) one within the fit's tolerance.
    start = edited["report"]["solve"]["depth_fit_start"]
    assert start == made_at
    fresh = _rilievo.make_relief(vertices, faces, {**handles, "depth_fit_start": start})
    assert np.allclose(edited["depth"], fresh["depth"], rtol=0, atol=1e-8 * np.abs(fresh["depth"]).max())
    like_a_fresh_run(edited, _rilievo.make_relief(vertices, faces, handles))
    for bad in (0.0, 4.5, float("nan"), "far", True):
        with pytest.raises(ValueError, match="depth_fit_start"):
            solver.resolve_handles({**handles, "depth_fit_start": bad})
    with pytest.raises(ValueError, match="does not exist"):
        solver.resolve_handles({"back": [len(vertices)]})
    with pytest.raises(ValueError, match="dict"):
        solver.resolve_handles(None)


def test_a_solver_says_what_it_keeps_in_memory():
    vertices, faces = bumps(40)
    solver = _rilievo.ReliefSolver(vertices, faces)
    kept = solver.memory_bytes
    # At least the mesh-sized arrays it keeps (the input, the welded surface, the relief, ...), at
    # most what the engine's estimate gives the whole run at its peak.
    assert kept > 20 * vertices.nbytes
    assert kept < _rilievo.estimate(vertices, faces, inspect=False)["estimate"]["peak_bytes"]
    handles = {name: ids.tolist() for name, ids in solver.relief()["handles"].items()}
    taken = set().union(*handles.values())
    handles["back"] += [int(v) for v in np.argsort(vertices[:, 2])[:40:4] if int(v) not in taken]
    solver.resolve_handles(handles)
    assert solver.memory_bytes > kept, "the update's columns and Schur complement are kept too"


def test_estimate_is_the_dry_run():
    vertices, faces = bumps(20)
    dry_run = _rilievo.estimate(vertices, faces, alpha=0.3)
    assert dry_run["input"]["vertices"] == len(vertices) and dry_run["input"]["faces"] == len(faces)
    # Its bumpy top and flat back are two open sheets, not joined at the rim: two parts, two holes.
    assert dry_run["input"]["parts"] == 2 and dry_run["input"]["hygiene"]["holes"] == 2
    estimate = dry_run["estimate"]
    assert estimate["vertices"] == len(vertices) and estimate["peak_bytes"] > 0 and estimate["seconds"] > 0
    assert estimate["fits"] == (estimate["peak_bytes"] <= estimate["memory_limit_bytes"])
    assert set(_rilievo.estimate(vertices, faces, inspect=False)) == {"estimate"}
    tight = _rilievo.estimate(vertices, faces, memory_limit_gb=1e-6)["estimate"]
    assert tight["memory_limit_bytes"] == pytest.approx(1e3) and not tight["fits"]
    with pytest.raises(ValueError, match="alpha"):
        _rilievo.estimate(vertices, faces, alpha=2.0)


def test_make_printable_gives_a_sized_relief_a_solid_and_a_height_map(tmp_path):
    vertices, faces = bumps(30)
    made = _rilievo.make_printable(vertices, faces, width_mm=50.0, depth=4.0, base_mm=2.0, margin_mm=3.0,
                                   samples=64, alpha=0.5, undercuts="fill")
    relief = made["relief"]
    assert relief.shape == vertices.shape
    assert abs(np.ptp(relief[:, 0]) - 50.0) < 0.05
    assert abs(relief[:, 2].max() - 4.0) < 4e-3
    solid, solid_faces = made["solid_vertices"], made["solid_faces"]
    assert solid_faces.dtype == np.int32 and solid_faces.shape[1] == 3 and len(solid_faces) > 0
    assert solid[:, 2].min() == -2.0 and abs(solid[:, 2].max() - 4.0) < 4e-3
    # Closed: every edge is shared by exactly two faces, once in each direction.
    edges = np.concatenate([solid_faces[:, [0, 1]], solid_faces[:, [1, 2]], solid_faces[:, [2, 0]]])
    directed = {tuple(e) for e in edges.tolist()}
    assert len(directed) == len(edges) and all((b, a) in directed for a, b in directed)
    height_map = made["height_map"]
    assert height_map.dtype == np.uint16 and height_map.max() == 65535 and height_map[0, 0] == 0
    assert made["report"]["print"]["depth_fit"]["solves"] >= 1
    _rilievo.write_mesh(str(tmp_path / "solid.stl"), solid, solid_faces)
    _rilievo.write_height_map(str(tmp_path / "map.png"), height_map)
    assert (tmp_path / "solid.stl").stat().st_size == 84 + 50 * len(solid_faces)  # binary STL
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert made["report"]["print"]["undercuts"] == "fill"
    with pytest.raises(ValueError, match="base thickness"):
        _rilievo.make_printable(vertices, faces, base_mm=-1.0)
    with pytest.raises(ValueError, match="unknown undercuts"):
        _rilievo.make_printable(vertices, faces, base_mm=1.0, undercuts="carve")


def test_make_printable_keeps_the_undercuts_and_writes_3mf(tmp_path):
    vertices, faces = bumps(30)
    made = _rilievo.make_printable(vertices, faces, width_mm=50.0, depth=4.0, base_mm=2.0, margin_mm=3.0,
                                   samples=64, alpha=0.5, undercuts="keep", resolution_mm=0.5)
    solid, solid_faces = made["solid_vertices"], made["solid_faces"]
    assert solid[:, 2].min() == -2.0 and abs(solid[:, 2].max() - 4.0) < 4e-3
    edges = np.concatenate([solid_faces[:, [0, 1]], solid_faces[:, [1, 2]], solid_faces[:, [2, 0]]])
    directed = {tuple(e) for e in edges.tolist()}
    assert len(directed) == len(edges) and all((b, a) in directed for a, b in directed)
    solid_report = made["report"]["print"]["solid"]
    assert made["report"]["print"]["undercuts"] == "keep" and solid_report["voxel_mm"] == 0.5
    encoding = locale.getpreferredencoding(False)
    _rilievo.write_solid(str(tmp_path / "solid.3mf"), solid, solid_faces)
    assert (tmp_path / "solid.3mf").read_bytes()[:2] == b"PK"  # a 3MF is a zip package
    assert locale.getpreferredencoding(False) == encoding, "writing the 3MF changed the process's locale"
    with pytest.raises(ValueError, match="not a solid file"):
        _rilievo.write_solid(str(tmp_path / "solid.gltf"), solid, solid_faces)
    with pytest.raises(ValueError, match="unknown parameter"):
        _rilievo.make_printable(vertices, faces, base_thickness=1.0)


def test_the_estimate_of_make_printable_has_the_solids_memory_and_what_it_would_be_refused_with():
    vertices, faces = bumps(30)
    keywords = dict(width_mm=50.0, depth=4.0, base_mm=2.0, margin_mm=3.0, alpha=0.5, resolution_mm=0.3)
    relief_only = _rilievo.estimate(vertices, faces, inspect=False)["estimate"]
    estimate = _rilievo.estimate(vertices, faces, inspect=False, **keywords)["estimate"]
    solid = estimate["solid"]
    assert solid["undercuts"] == "keep" and solid["resolution_mm"] == 0.3 and solid["area_mm2"] > 0
    assert estimate["peak_bytes"] == pytest.approx(relief_only["peak_bytes"] + solid["peak_bytes"])
    assert estimate["seconds"] == pytest.approx(relief_only["seconds"] + solid["seconds"])
    assert estimate["fits"] and "refusal" not in estimate
    made = _rilievo.make_printable(vertices, faces, **keywords)
    figures = made["report"]["print"]["solid"]
    assert abs(solid["area_mm2"] - figures["area_mm2"]) < 0.25 * figures["area_mm2"]
    assert set(figures["step_seconds"]) >= {"volume", "meshing", "simplifying"}
    # Over the limit: the estimate says so and how; the run is refused with the same words, before it starts.
    keywords["resolution_mm"] = 0.05
    fine = _rilievo.estimate(vertices, faces, inspect=False, **keywords)["estimate"]
    limit_gb = (relief_only["peak_bytes"] + 0.5 * fine["solid"]["peak_bytes"]) / 1e9
    tight = _rilievo.estimate(vertices, faces, inspect=False, memory_limit_gb=limit_gb, **keywords)["estimate"]
    assert not tight["fits"] and tight["solid"]["finest_resolution_mm"] > 0.05
    assert f"choose a resolution of at least {tight['solid']['finest_resolution_mm']:g} mm" in tight["refusal"]
    heard = []
    with pytest.raises(ValueError) as refused:
        _rilievo.make_printable(vertices, faces, memory_limit_gb=limit_gb, progress=lambda *told: heard.append(told),
                                **keywords)
    assert str(refused.value) == tight["refusal"] and heard == []


def test_progress_hears_the_plate_stages_steps_when_it_takes_them_and_cancel_stops_one():
    vertices, faces = bumps(30)
    keywords = dict(width_mm=50.0, depth=4.0, base_mm=2.0, margin_mm=3.0, alpha=0.5, resolution_mm=0.3)
    steps = []

    def progress(stage, seconds, step=None, fraction=None):
        if fraction is not None:
            assert stage == "plate" and seconds is None
            steps.append((step, fraction))

    _rilievo.make_printable(vertices, faces, progress=progress, **keywords)
    assert [step for step, _ in steps][0] == "sampling the front" and "meshing" in {step for step, _ in steps}
    fractions = [fraction for _, fraction in steps]
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] and fractions[-1] <= 1.0
    # A callable of two arguments is told the stages alone, as before.
    told = []
    _rilievo.make_printable(vertices, faces, progress=lambda stage, seconds: told.append(stage), **keywords)
    assert "plate" in told
    # Set while the solid is meshed, cancel stops it there.
    cancel = threading.Event()

    def stop_while_meshing(stage, seconds, step=None, fraction=None):
        if step == "meshing":
            cancel.set()

    with pytest.raises(_rilievo.Cancelled, match="meshing"):
        _rilievo.make_printable(vertices, faces, progress=stop_while_meshing, cancel=cancel, **keywords)


def test_the_gil_is_released_while_the_engine_works():
    vertices, faces = bumps(120)
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    counter = threading.Thread(target=count)
    counter.start()
    before = ticks
    _rilievo.make_relief(vertices, faces)
    during = ticks - before
    done.set()
    counter.join()
    assert during > 1000, "the other thread could not run while the engine worked"


def test_progress_hears_each_stage_start_and_end_from_a_worker_thread():
    vertices, faces = bumps(30)
    heard = []
    result = {}

    def work():
        result["relief"] = _rilievo.make_relief(vertices, faces, progress=lambda stage, seconds: heard.append(
            (stage, seconds, threading.current_thread().name)))

    worker = threading.Thread(target=work, name="worker")
    worker.start()
    worker.join()
    seconds = result["relief"]["report"]["seconds"]
    stages = [stage for stage, ended, _ in heard if ended is not None]
    # Each stage's seconds once, those of a stage run twice (two t on a model of parts) added.
    assert sorted(set(stages)) == sorted(key for key in seconds if key != "total")
    # A model of parts is made at two t; when the second selects the first's handles again, which
    # would make the same relief, the run ends on that selection's last stage.
    assert stages[0] == "frame"
    assert stages[-1] == "quality" or (stages[-1] == "connect" and stages.count("quality") == 1)
    assert [stage for stage, ended, _ in heard if ended is None] == stages
    assert {thread for _, _, thread in heard} == {"worker"}


def test_cancel_stops_the_run_at_the_next_stage_boundary():
    vertices, faces = bumps(30)
    cancel = threading.Event()
    started = []

    def progress(stage, seconds):
        if seconds is None:
            started.append(stage)
        if stage == "targets" and seconds is not None:
            cancel.set()

    with pytest.raises(_rilievo.Cancelled, match="cancelled after computing the handles' targets"):
        _rilievo.make_relief(vertices, faces, progress=progress, cancel=cancel)
    assert started[-1] == "targets" and "solve" not in started
    solver = _rilievo.ReliefSolver(vertices, faces)
    with pytest.raises(_rilievo.Cancelled, match="cancelled before"):
        solver.resolve_alpha(0.3, cancel=cancel)


def test_an_exception_in_progress_stops_the_run_and_is_raised():
    vertices, faces = bumps(20)

    def progress(stage, seconds):
        if stage == "enhance":
            raise KeyError("the callback's own")

    with pytest.raises(KeyError, match="the callback's own"):
        _rilievo.make_relief(vertices, faces, progress=progress)


def test_memory_that_runs_out_is_a_memory_error_naming_the_stage(tmp_path):
    # In a process where every allocation above 8 MB fails, as on a machine without the memory.
    script = tmp_path / "run.py"
    assert "RILIEVO_LARGE_ALLOCATIONS_FAIL" in os.environ, "the ctest entry names the library that fails allocations"
    script.write_text(
        "import os, sys\n"
        f"sys.path.insert(0, {os.path.dirname(__file__)!r})\n"
        "from test_module import _rilievo, bumps\n"  # the same module and mesh as this test's
        "vertices, faces = bumps(140)\n"
        "os.environ['RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB'] = '8'\n"
        "try:\n"
        "    _rilievo.make_relief(vertices, faces)\n"
        "except MemoryError as error:\n"
        "    print('MemoryError:', error)\n")
    import subprocess
    environment = dict(os.environ, LD_PRELOAD=os.environ["RILIEVO_LARGE_ALLOCATIONS_FAIL"])
    run = subprocess.run([sys.executable, str(script)], env=environment, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert re.fullmatch(r"MemoryError: out of memory while [a-z' ]+ \(about [0-9.]+ GB needed, [0-9.e+]+ GB free\)\n",
                        run.stdout), run.stdout + run.stderr


def test_every_parameter_of_the_table_is_a_keyword_with_its_default():
    vertices, faces = bumps(10)
    table = _rilievo.parameters()
    assert {p["name"] for p in table} >= {"alpha", "beta", "t", "theta", "vd", "grid", "groups", "epsilon", "connect",
                                          "method", "depth", "width_mm", "base_mm", "dpi"}
    for parameter in table:
        given = {parameter["name"]: parameter["default"]}
        if parameter["scope"] == "relief":
            assert _rilievo.make_relief(vertices, faces, **given)["report"]["params"][parameter["name"]] is not None \
                or parameter["default"] is None
        else:
            _rilievo.make_printable(vertices, faces, **given)
        with pytest.raises(ValueError, match="unknown parameter"):
            _rilievo.make_relief(vertices, faces, **{parameter["name"] + "_typo": parameter["default"]})


def test_the_stubs_name_every_keyword_of_the_table():
    stubs = os.path.join(os.path.dirname(__file__), "..", "..", "python", "rilievo", "_rilievo.pyi")
    text = open(stubs).read()
    relief_keywords = text[text.index("def make_relief("):text.index(") -> Relief:")]
    printable_keywords = text[text.index("def make_printable("):text.index(") -> Printable:")]
    for parameter in _rilievo.parameters():
        where = relief_keywords if parameter["scope"] == "relief" else printable_keywords
        assert f"    {parameter['name']}:" in where, f"{parameter['name']} is missing from _rilievo.pyi"
