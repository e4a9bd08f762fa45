"""`explainable-nav report`: one HTML page of a recorded run. Its figures are checked against the
run as it was made (each plan's route length recomputed from the map's corridors), its pictures
against the map drawn under them, its robots and files against how they were recorded, and
damaged or foreign files give one line."""

from __future__ import annotations

import html
import io
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import Writer
from std_msgs.msg import String

from explainable_nav.cli import main
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap
from explainable_nav.report.html import write_report
from explainable_nav.report.maps import draw
from explainable_nav.report.data import MapData
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav.ros.recording.recover import recover
from explainable_nav.ros.recording.report_read import read_runs
from explainable_nav.ros.sample_run import SampleRun, write_sample_run
from nav_helpers import XPLANNING, needs_shared

FLOOR_GOALS = ["lab", "cafe", "office_3", "server_room", "lobby", "kitchen"]


def floor():
    return load_map(find_config("maps/default_floor.yaml"))


@pytest.fixture(scope="module")
def sample(tmp_path_factory) -> SampleRun:
    path = tmp_path_factory.mktemp("report") / "run.mcap"
    return write_sample_run(path, floor(), "lobby", FLOOR_GOALS, replan_at=[0], prefer_at=[1], error_at=[3])


def route_length(solved) -> float:
    """Metres along the plan, from the solver's own map (not the recorded context)."""
    nav = solved.navmap
    return sum(nav.corridor(s["location"], s["target"]).length
               for s in plan_steps(solved.mdp, solved.contrast.solution.policy) if s.get("action") == "moveTo")


def report(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["report", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_the_summary_counts_what_the_run_did(sample: SampleRun) -> None:
    [run] = read_runs([sample.path])
    s = run.summary
    assert s.goals == len(FLOOR_GOALS)  # the refused goal was a goal too
    assert s.errors == sample.errors == 1
    assert s.changes == len(sample.change_texts) >= 1
    assert s.explanations == len(sample.texts) + len(sample.change_texts)
    assert s.corrections == sample.corrections == 1
    assert s.unproven == 0  # the floor's alternatives are all proven within the time limit
    expected = sum(route_length(x) for x in sample.solved if x.plan_id not in sample.replaced)
    assert s.distance == pytest.approx(expected, abs=1e-6) and expected > 0
    for plan, solved in zip([p for p in run.plans if not p.answer], sample.solved):
        assert plan.plan_id == solved.plan_id and plan.distance == pytest.approx(route_length(solved))


def test_the_page_has_every_plan_its_words_alternatives_and_each_change(sample: SampleRun, tmp_path, capsys) -> None:
    out = tmp_path / "report.html"
    code, said, err = report(capsys, str(sample.path), "--out", str(out))
    assert (code, err) == (0, "") and str(out) in said
    page = out.read_text()
    for text in sample.texts + sample.change_texts:
        assert html.escape(text) in page
    for solved in sample.solved:
        assert f'id="robot-1-plan-{solved.plan_id}"' in page
        # one panel per plan and per alternative, each with its route drawn
    panels = sum(1 + len(x.contrast.alternatives) for x in sample.solved) + 2 * len(sample.change_texts)
    assert page.count('<use href="#map-') == panels + 2  # + the maps section (the map before and after)
    assert page.count("<image id=") == 2  # each distinct map once: before and after the crowd
    assert "no route from" in page and "prefer (changed)" in page and "priorities" not in page.split("<body>")[0]
    assert "http://" not in page and "https://" not in page  # nothing fetched


def test_a_route_is_drawn_where_the_map_picture_has_its_locations() -> None:
    """The picture's own pixels: a location's marker (its area's colour) is where ``pixel`` puts it."""
    from PIL import Image

    nav = floor()
    m = MapData(tuple((loc.id, loc.x, loc.y, loc.area.value) for loc in nav.locations),
                tuple((c.a, c.b, c.length, c.density.value) for c in nav.corridors))
    picture = draw(m)
    image = np.asarray(Image.open(io.BytesIO(picture.png)).convert("RGB")).astype(int)
    assert image.shape[:2] == (picture.height, picture.width)
    colours = {"public": (0x22, 0xdd, 0x22), "semi-private": (0xff, 0xee, 0x00), "private": (0xee, 0x11, 0x11)}
    for loc in nav.locations:
        x, y = picture.pixel(loc.x, loc.y)
        # a 5x5 patch a little off the centre (the id is written on the marker's centre)
        patch = image[int(y) + 3:int(y) + 6, int(x) - 2:int(x) + 3].reshape(-1, 3)
        want = np.array(colours[loc.area.value])
        assert (np.abs(patch - want).sum(axis=1) < 60).any(), f"{loc.id} at {x:.0f},{y:.0f}"


def test_robots_in_namespaces_and_files_get_a_section_each(tmp_path) -> None:
    nav = floor()
    a = write_sample_run(tmp_path / "r1.mcap", nav, "lobby", ["lab", "cafe"], namespace="/robot1")
    b = write_sample_run(tmp_path / "r2.mcap", nav, "lab", ["kitchen"], namespace="/robot2")
    # two robots recorded without a namespace: both files hold a planner's requests, so two runs
    c = write_sample_run(tmp_path / "c.mcap", nav, "lobby", ["lab"])
    d = write_sample_run(tmp_path / "d.mcap", nav, "lobby", ["cafe"])
    runs = read_runs([a.path, b.path, c.path, d.path])
    assert [r.name for r in runs] == ["/robot1", "/robot2", "/ (c.mcap)", "/ (d.mcap)"]
    assert [r.summary.goals for r in runs] == [2, 1, 1, 1]
    page = write_report(runs)
    assert all(f'id="robot-{i}"' in page for i in range(1, 5)) and "all robots" in page
    # one file with two robots in it
    with McapRecorder(tmp_path / "both.mcap", handle_signals=False) as rec:
        write_sample_run(rec.path, nav, "lobby", ["lab"], namespace="/r1", recorder=rec)
        write_sample_run(rec.path, nav, "cafe", ["lobby"], namespace="/r2", recorder=rec)
    assert [(r.name, r.summary.goals) for r in read_runs([rec.path])] == [("/r1", 1), ("/r2", 1)]


def test_the_planner_and_explainer_files_of_one_run_are_one_robot(tmp_path) -> None:
    run = write_sample_run(tmp_path / "all.mcap", floor(), "lobby", ["lab", "cafe"])
    [whole] = read_runs([run.path])
    planner, explainer = tmp_path / "planner.mcap", tmp_path / "explainer.mcap"
    kept = {"planner": ("/planner/", "/explainable_nav/plan", "/explainable_nav/context", "/explainable_nav/status"),
            "explainer": ("/explainable_nav/explanation", "/explainable_nav/plan", "/explainable_nav/context")}
    from explainable_nav.ros.recording.replay import read_recording

    full = read_recording(run.path)
    for path, prefixes in ((planner, kept["planner"]), (explainer, kept["explainer"])):
        with McapRecorder(path, handle_signals=False) as rec:
            for m in full.messages:
                if m.topic.startswith(prefixes):
                    rec.record_serialized(m.topic, m.type_name, m.data, 10, m.stamp_ns)
    [merged] = read_runs([planner, explainer])
    assert [p.text for p in merged.plans] == [p.text for p in whole.plans] == run.texts
    assert merged.summary == whole.summary
    [alone] = read_runs([planner])  # the planner's file alone: the plans, without their words
    assert [p.plan_id for p in alone.plans] == [1, 2] and not any(p.text for p in alone.plans)
    assert alone.summary.explanations == 0 and alone.summary.distance == pytest.approx(whole.summary.distance)


def _cut_copy(tmp_path: Path) -> tuple[Path, SampleRun]:
    """A recording as a SIGKILL leaves it: flushed chunks, no summary (copied while still open)."""
    rec = McapRecorder(tmp_path / "live.mcap", flush_interval=0, handle_signals=False)
    made = write_sample_run(rec.path, floor(), "lobby", ["lab", "cafe", "kitchen"], recorder=rec)
    cut = tmp_path / "cut.mcap"
    shutil.copyfile(rec.path, cut)
    rec.close()
    return cut, made


def test_a_cut_off_recording_reports_and_says_where_it_ends(tmp_path, capsys) -> None:
    cut, made = _cut_copy(tmp_path)
    out = tmp_path / "cut.html"
    code, _, err = report(capsys, str(cut), "--out", str(out))
    assert (code, err) == (0, "")
    page = out.read_text()
    assert "was cut off" in page and "the recording ends at" in page.lower()
    assert all(html.escape(t) in page for t in made.texts)
    fixed = recover(cut, tmp_path / "fixed.mcap").output
    [run] = read_runs([fixed])
    assert not run.truncated and "the recording ends at 2025-12-06 05:47:00" in run.ending
    assert run.events[-1].kind == "end" and len(run.plans) == 3


def test_a_recording_that_stops_mid_solve_says_so(tmp_path) -> None:
    with McapRecorder(tmp_path / "mid.mcap", handle_signals=False) as rec:
        write_sample_run(rec.path, floor(), "lobby", ["lab"], recorder=rec)
        from explainable_nav_msgs.msg import PlannerStatus

        rec.record("/explainable_nav/status", PlannerStatus(state=PlannerStatus.SOLVING, plan_id=2), 10,
                   stamp_ns=1_765_000_100 * 10 ** 9)
    [run] = read_runs([rec.path])
    assert "while plan 2 was being solved" in run.ending


def _foreign_mcap(path: Path) -> Path:
    with McapRecorder(path, handle_signals=False) as rec:
        rec.record("/chatter", String(data="hello"), 10, stamp_ns=1)
    return path


def _json_mcap(path: Path) -> Path:
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        channel = writer.register_channel("/json", "json", writer.register_schema("Thing", "jsonschema", b"{}"))
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()
    return path


@pytest.mark.parametrize("make_bad, says", [
    (_foreign_mcap, "not an explainable_nav recording"),
    (_json_mcap, "not ROS 2 cdr"),
    (lambda p: p.write_text("not an mcap at all") and p, "not an MCAP file"),
    (lambda p: p, "no such file"),
], ids=["other-ros-mcap", "json-mcap", "text-file", "missing"])
def test_a_file_that_is_not_ours_gives_one_line(tmp_path, capsys, make_bad, says: str) -> None:
    bad = make_bad(tmp_path / "bad.mcap")
    out = tmp_path / "r.html"
    code, said, err = report(capsys, str(bad), "--out", str(out))
    assert code == 2 and said == "" and not out.exists()
    assert len(err.strip().splitlines()) == 1 and says in err and str(bad) in err, err


@pytest.mark.parametrize("out, says", [("r.txt", "must end in .html"), ("nowhere/r.html", "does not exist")])
def test_a_bad_out_path_gives_one_line(sample: SampleRun, tmp_path, capsys, out: str, says: str) -> None:
    code, _, err = report(capsys, str(sample.path), "--out", str(tmp_path / out))
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1


def test_an_alternative_not_proven_optimal_is_counted_and_marked(tmp_path, make_explanation) -> None:
    msg = make_explanation("Unproven words.", plan_id=1)
    from explainable_nav_msgs.msg import Alternative, Plan

    msg.alternatives = [Alternative(plan=Plan(), improves="time", proven_optimal=False, gap=0.25),
                        Alternative(plan=Plan(), improves="time", proven_optimal=True)]
    with McapRecorder(tmp_path / "u.mcap", handle_signals=False) as rec:
        rec.record("/explainable_nav/explanation", msg, 10, stamp_ns=10)
    [run] = read_runs([rec.path])
    assert run.summary.unproven == 1 and run.summary.explanations == 1
    page = write_report([run])
    assert "not proven optimal, gap 25.0%" in page and "Unproven words." in page


def test_a_lattice_roadmap_reports_without_labels(tmp_path) -> None:
    occ = np.zeros((40, 60), dtype=int)
    occ[10:30, 25:35] = 100  # a block in the middle
    nav = build_roadmap(Grid(occ, 0.25), RoadmapParams(spacing=0.5))
    ids = nav.ids
    made = write_sample_run(tmp_path / "lattice.mcap", nav, ids[0], [ids[-1]], lattice=True)
    [run] = read_runs([made.path])
    [m] = run.maps.values()
    assert m.lattice and len(m.locations) == len(ids) > 80
    assert run.plans[0].distance == pytest.approx(route_length(made.solved[0]))
    page = write_report([run])
    assert html.escape(made.texts[0]) in page
    route = re.search(r'<polyline points="([^"]+)"', page).group(1)
    assert len(route.split()) >= 2
    # drawn as a lattice (one collection): each corridor's midpoint is on a drawn line, a
    # midpoint where there is no corridor (the block's middle) is background
    from PIL import Image

    picture = draw(m)
    image = np.asarray(Image.open(io.BytesIO(picture.png)).convert("L")).astype(int)
    where = {i: (x, y) for i, x, y, _ in m.locations}
    for a, b, _, _ in m.corridors[::97]:
        px, py = picture.pixel((where[a][0] + where[b][0]) / 2, (where[a][1] + where[b][1]) / 2)
        assert image[int(round(py)) - 1:int(round(py)) + 2, int(round(px)) - 1:int(round(px)) + 2].min() < 200
    px, py = picture.pixel(30 * 0.25, 20 * 0.25)  # the block: rows 10..30, cols 25..35 of 0.25 m cells
    assert image[int(py) - 2:int(py) + 3, int(px) - 2:int(px) + 3].min() > 240


@needs_shared
def test_the_study_floor_reports(tmp_path) -> None:
    nav = load_map(XPLANNING / "maps" / "GHC7-map0.json")
    ids = nav.ids
    made = write_sample_run(tmp_path / "study.mcap", nav, ids[0], [ids[len(ids) // 2], ids[-1]], replan_at=[0])
    [run] = read_runs([made.path])
    assert run.summary.goals == 2 and [p.text for p in run.plans] == made.texts
    assert run.summary.distance == pytest.approx(
        sum(route_length(x) for x in made.solved if x.plan_id not in made.replaced))
    assert all(html.escape(t) in write_report([run]) for t in made.texts + made.change_texts)


def test_service_questions_and_answers_are_on_the_timeline(tmp_path) -> None:
    made = write_sample_run(tmp_path / "q.mcap", floor(), "lobby", ["lab", "cafe"], explain_at=[1], check_at=[0])
    [run] = read_runs([made.path])
    kinds = [(e.kind, e.text) for e in run.events]
    assert ("question", "is the plan right for these priorities? (travel_time 1, collision 500, intrusiveness 1)") \
        in kinds
    said = "yes, the plan is also the best for them" if made.aligned[0] else "no: another plan would save"
    assert any(k == "answer" and t.startswith("preference check: " + said) for k, t in kinds)
    [answer] = [p for p in run.plans if p.answer]
    assert answer.text == made.answers[0] and answer.plan_id == 2
    assert any(e.kind == "answer" and e.anchor == answer.anchor for e in run.events)
    assert run.summary.explanations == len(made.texts) + 1
    assert f'id="robot-1-{answer.anchor}"' in write_report([run])


def test_a_patrol_reports_its_round(tmp_path) -> None:
    made = write_sample_run(tmp_path / "patrol.mcap", floor(), "h1", [("h1", "h3", "n2")])
    [run] = read_runs([made.path])
    [plan] = run.plans
    assert plan.criterion == "average" and plan.goal == "" and plan.text == made.texts[0]
    assert run.summary.goals == 1 and run.summary.distance == pytest.approx(route_length(made.solved[0]))
    assert any(e.kind == "goal" and e.text.startswith("patrol h1 → h3 → n2") for e in run.events)
    assert html.escape(made.texts[0]) in write_report([run])


def test_every_timeline_link_has_its_section(sample: SampleRun) -> None:
    [run] = read_runs([sample.path])
    page = write_report([run])
    links = re.findall(r'<a href="#(robot-1-[^"]+)"', page)
    assert links and all(f'id="{target}"' in page for target in links)
    error = next(e for e in run.events if e.kind == "error")
    plan_id = int(re.match(r"plan (\d+):", error.text).group(1))
    refused = next(e for e in run.events if e.kind == "goal" and e.text.endswith(f"plan {plan_id}"))
    assert refused.anchor == "" and plan_id not in [p.plan_id for p in run.plans]


def test_a_damaged_message_is_one_timeline_line_and_the_rest_reports(tmp_path) -> None:
    with McapRecorder(tmp_path / "damaged.mcap", handle_signals=False) as rec:
        made = write_sample_run(rec.path, floor(), "lobby", ["lab", "cafe"], recorder=rec)
        rec.record_serialized("/explainable_nav/explanation", "explainable_nav_msgs/msg/Explanation",
                              b"\x00\x01\x00\x00garbage", 10, stamp_ns=made.solved and 1_765_000_005 * 10 ** 9)
        rec.record("/planner/requests", String(data="{not json"), 10, stamp_ns=1_765_000_006 * 10 ** 9)
    [run] = read_runs([rec.path])
    assert [p.text for p in run.plans] == made.texts
    bad = [e.text for e in run.events if e.kind == "error"]
    assert len(bad) == 2 and all("cannot be read" in t and t.endswith("skipped") for t in bad), bad
    assert run.summary.errors == 0  # the robot made no error; the file was damaged


def test_the_page_writer_imports_no_ros() -> None:
    import subprocess
    import sys

    code = ("import sys, explainable_nav.report.html, explainable_nav.report.maps, explainable_nav.report.data; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'std_msgs')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stderr[-2000:] + out.stdout


def test_an_old_recording_with_json_context_and_preferences_reports(tmp_path) -> None:
    from test_replay_old_recordings import _old_recording

    log, text = _old_recording(tmp_path / "old.mcap")
    [run] = read_runs([log])
    assert [p.text for p in run.plans] == [text] and run.plans[0].map_key in run.maps
    assert any(e.kind == "question" and "travel_time 1" in e.text for e in run.events)
    assert run.summary.goals == 1 and run.summary.explanations == 1
