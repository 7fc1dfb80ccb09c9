"""The add-on's bpy-free helpers (addon/rilievo/core.py) against the real engine: the stages a run
reports are the ones its progress expects, the share done only grows and ends below 1 until the
run is done, and the table's millimetres are scene units converted at the scene's scale.

RILIEVO_MODULE_DIR=build/addon/rilievo python -m pytest tests/python
"""
import importlib.util
import os
import sys

import numpy as np
import pytest

from test_module import _rilievo, bumps

ADDON = os.environ.get("RILIEVO_MODULE_DIR") or os.path.join(os.path.dirname(__file__), "..", "..", "addon", "rilievo")
spec = importlib.util.spec_from_file_location("rilievo_addon_core", os.path.join(ADDON, "core.py"))
core = importlib.util.module_from_spec(spec)
spec.loader.exec_module(core)  # core.py imports no bpy: it loads without Blender


def heard_stages(run):
    events = []
    run(lambda stage, seconds: events.append((stage, seconds)))
    starts = [stage for stage, seconds in events if seconds is None]
    assert starts == [stage for stage, seconds in events if seconds is not None], "each stage starts and ends"
    return starts, events


@pytest.mark.parametrize("method", ["paper", "compress", "ams"])
def test_a_first_run_reports_the_stages_its_progress_expects(method):
    vertices, faces = bumps(16)
    starts, _ = heard_stages(lambda progress: _rilievo.make_relief(vertices, faces, method=method, progress=progress))
    expected = core.expected_stages(method=method)
    # bumps is two sheets: a model of several parts with t left to the run selects its handles at
    # two t and makes its relief again, the stages after locate twice, unless the second t selects
    # the same handles (the progress counts a repeated stage once).
    again, same = expected[:2] + expected[2:] * 2, expected + list(core.SELECTING)
    assert starts in ((again, same) if method == "paper" else (expected,))


def test_a_run_with_given_handles_and_a_resolve_report_theirs():
    vertices, faces = bumps(16)
    handles = {name: ids.tolist() for name, ids in _rilievo.make_relief(vertices, faces)["handles"].items()}
    starts, _ = heard_stages(lambda progress: _rilievo.make_relief(vertices, faces, handles, progress=progress))
    assert starts == core.expected_stages(handles_given=True)
    solver = _rilievo.ReliefSolver(vertices, faces)
    starts, _ = heard_stages(lambda progress: solver.resolve_handles(handles, progress=progress))
    assert starts == core.expected_stages(first_run=False, handles_given=True)


def test_make_printable_reports_the_plate_last():
    vertices, faces = bumps(16)
    starts, _ = heard_stages(lambda progress: _rilievo.make_printable(
        vertices, faces, width_mm=30.0, base_mm=2.0, dpi=50.0, progress=progress))
    # Its depth fit may solve again: the stages repeat, and the progress counts each once.
    expected = core.expected_stages(printing=True)
    assert starts[:len(expected) - 1] == expected[:-1] and starts[-1] == "plate"
    assert set(starts) == set(expected)


def test_the_share_done_follows_the_stages_and_only_grows():
    vertices, faces = bumps(16)
    _, events = heard_stages(lambda progress: _rilievo.make_relief(vertices, faces, progress=progress))
    progress = core.StageProgress(core.expected_stages(), expected_seconds=1e6)  # no creeping within a stage
    shares = [progress.share(0.0)]
    for when, (stage, seconds) in enumerate(events, start=1):
        progress.heard(stage, seconds, float(when))
        shares.append(progress.share(when + 0.5))
        if seconds is None:
            assert progress.text(when + 0.5).startswith(core.stage_label(stage))
    assert shares[0] == 0.0 and all(b >= a for a, b in zip(shares, shares[1:]))
    assert 0.95 < shares[-1] < 1.0, "every stage ended: all but the last hundredth"
    solve_start = next(i for i, (stage, seconds) in enumerate(events, start=1) if stage == "solve" and seconds is None)
    assert shares[solve_start] < 0.25 < shares[solve_start + 1], "the solve is most of a first run"


def test_a_long_stage_creeps_but_never_claims_its_end():
    progress = core.StageProgress(core.expected_stages(), expected_seconds=10.0)
    for stage in ("frame", "locate", "back_handles", "attach", "connect", "targets", "enhance"):
        progress.heard(stage, None, 0.0)
        progress.heard(stage, 0.1, 0.0)
    progress.heard("solve", None, 0.0)
    weights = {stage: core.STAGES[stage][1] for stage in core.expected_stages()}
    solve = weights["solve"] / sum(weights.values())
    typical = 10.0 * core.STAGES["solve"][1] / 100.0
    at_start = progress.share(0.0)
    on_time = progress.share(typical)
    assert on_time - at_start == pytest.approx(2.0 / 3.0 * solve)
    later = [progress.share(typical * factor) for factor in (2, 5, 20, 1000)]  # a slower machine
    assert all(b > a for a, b in zip([on_time] + later, later)), "it keeps moving while the stage runs"
    assert later[-1] - at_start < solve and later[-1] < 0.99
    assert progress.text(1000.0).startswith("Solving")


def test_a_stage_that_tells_its_steps_moves_by_them_and_says_them():
    vertices, faces = bumps(20)
    estimate = _rilievo.estimate(vertices, faces, inspect=False, width_mm=40.0, base_mm=2.0, resolution_mm=0.2)["estimate"]
    weights = core.stage_weights(estimate)
    relief_seconds = estimate["seconds"] - estimate["solid"]["seconds"]
    assert weights["plate"] == pytest.approx(100.0 * estimate["solid"]["seconds"] / relief_seconds)
    assert core.stage_weights(_rilievo.estimate(vertices, faces, inspect=False)["estimate"]) == {}
    stages = core.expected_stages(printing=True)
    progress = core.StageProgress(stages, expected_seconds=1e6, weights={"plate": 300.0})
    for stage in stages[:-1]:
        progress.heard(stage, None, 0.0)
        progress.heard(stage, 0.1, 0.0)
    progress.heard("plate", None, 0.0)
    total = sum(progress._weight(stage) for stage in stages)
    before = progress.share(0.0)
    assert before == pytest.approx((total - 300.0) / total)
    progress.heard("plate", None, 1.0, step="simplifying", fraction=0.5)
    assert progress.share(1.0) == pytest.approx(before + 0.5 * 300.0 / total)
    assert progress.text(1.0).startswith("Simplifying — ")
    progress.heard("plate", None, 2.0, step="closing with the plate", fraction=0.95)
    assert progress.share(2.0) == pytest.approx(before + 0.95 * 300.0 / total)
    progress.heard("plate", 3.0, 3.0)
    assert progress.text(3.0).startswith("Starting") and progress.share(3.0) == pytest.approx(0.99)


def test_millimetres_are_scene_units_at_the_scene_scale():
    width = next(p for p in _rilievo.parameters() if p["name"] == "width_mm")
    epsilon = next(p for p in _rilievo.parameters() if p["name"] == "epsilon")
    assert core.is_length(width) and core.is_length(epsilon)

    class Settings:
        width_mm = 0.12  # scene units: 120 mm at a scale of 1 (one unit, one metre)
        epsilon = 0.5
        epsilon_auto = False

    assert core.engine_value(width, Settings(), core.mm_per_unit(1.0)) == pytest.approx(120.0)
    Settings.width_mm = 120.0  # at a scale of 0.001, one unit is a millimetre
    assert core.engine_value(width, Settings(), core.mm_per_unit(0.001)) == pytest.approx(120.0)
    assert core.engine_value(epsilon, Settings(), core.mm_per_unit(0.001)) == 0.5, "input units stay the model's"


def test_the_estimate_lines_read_the_dry_run():
    vertices, faces = bumps(20)
    lines = dict(core.estimate_lines(_rilievo.estimate(vertices, faces)))
    assert lines["Vertices"] == f"{len(vertices):,}" and lines["Parts"] == "2"  # its top and its back are not joined
    assert lines["Memory"].endswith(("MB", "GB")) and lines["Time"].startswith("about ")
    assert set(dict(core.estimate_lines(_rilievo.estimate(vertices, faces, inspect=False)))) == {"Memory", "Time"}
    # With Make Printable's estimate beside it, its solid's memory and time; over the limit, where it would fit.
    dry_run = _rilievo.estimate(vertices, faces, inspect=False)
    dry_run["printable"] = _rilievo.estimate(vertices, faces, inspect=False, width_mm=40.0, base_mm=2.0,
                                             resolution_mm=0.05)["estimate"]
    lines = dict(core.estimate_lines(dry_run))
    assert lines["Solid memory"].endswith(("MB", "GB")) and lines["Solid time"].startswith("about ")
    assert "Fits at" not in lines
    solid = dry_run["printable"]["solid"]
    dry_run["printable"] = _rilievo.estimate(vertices, faces, inspect=False, width_mm=40.0, base_mm=2.0, resolution_mm=0.05,
                                             memory_limit_gb=(0.5 * solid["peak_bytes"] + dry_run["estimate"]["peak_bytes"]) / 1e9)["estimate"]
    assert dict(core.estimate_lines(dry_run))["Fits at"] == f"{dry_run['printable']['solid']['finest_resolution_mm']:g} mm"


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))


def test_several_objects_join_into_the_engines_mesh_and_split_back():
    vertices, faces = bumps(8)
    other = vertices + 3.0
    joined, triangles, counts = core.join_meshes([(vertices, faces), (other, faces[:5])])
    assert counts == [len(vertices), len(other)]
    assert np.array_equal(joined, np.concatenate([vertices, other]))
    assert np.array_equal(triangles[len(faces):], faces[:5] + len(vertices))
    # The engine's one relief of them comes back as one relief per object, each in its own indices.
    made = _rilievo.make_relief(joined, triangles, alpha=0.4, threads=1)
    parts = core.split_rows(made["vertices"], counts)
    assert [len(part) for part in parts] == counts
    handles = core.split_handles(made["handles"], counts)
    assert all(0 <= i < count for part, count in zip(handles, counts) for name in core.GROUPS for i in part[name])
    back = core.join_handles(handles, counts)
    assert {name: sorted(back[name]) for name in core.GROUPS} == {name: sorted(made["handles"][name].tolist())
                                                                 for name in core.GROUPS}


def test_a_camera_clip_range_must_hold_the_object():
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (4, 6) for z in (-1, 1)], dtype=float)
    eye, view = (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    assert core.outside_clip(eye, view, corners, 0.1, 100.0) is None
    assert "clip start" in core.outside_clip(eye, view, corners, 4.5, 100.0)
    assert "clip end" in core.outside_clip(eye, view, corners, 0.1, 5.0)
