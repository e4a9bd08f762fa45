"""The report in a real browser (headless Chromium, Debian's ``chromium``): no console error,
every section of every robot present, each map picture decoded with its size, the words of a
known explanation on the page, and nothing fetched from the network."""

from __future__ import annotations

from pathlib import Path

import pytest

from browser import chromium, load
from explainable_nav.cli import main
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.report.html import SECTIONS
from explainable_nav.ros.sample_run import write_sample_run

pytestmark = [pytest.mark.skipif(chromium() is None, reason="chromium is not installed "
                                 "(apt-get install -y chromium; .ci/run installs it where it can)"),
              pytest.mark.timeout(300)]

#: What the page holds, as the browser sees it: every robot's sections, every map decoded by the
#: browser itself (naturalWidth), every panel's map reference resolved, any network resource.
SCRIPT = """(async () => {
  const robots = [...document.querySelectorAll('section.robot')].map(r => ({
    name: r.dataset.robot,
    sections: [...r.querySelectorAll('[data-section]')].map(e => e.dataset.section)}));
  const maps = await Promise.all([...document.querySelectorAll('defs image')].map(async i => {
    const im = new Image(); im.src = i.href.baseVal;
    try { await im.decode(); } catch (e) { return {id: i.id, width: 0}; }
    return {id: i.id, width: im.naturalWidth, height: im.naturalHeight,
            declared: [+i.getAttribute('width'), +i.getAttribute('height')]};
  }));
  const uses = [...document.querySelectorAll('use')].map(u => u.getAttribute('href'));
  const unresolved = uses.filter(h => !document.getElementById(h.slice(1)));
  const network = performance.getEntriesByType('resource').map(e => e.name).filter(n => !n.startsWith('data:'));
  const opened = [...document.querySelectorAll('details[open] svg[role=img]')].map(s => s.getBoundingClientRect().width);
  return {robots, maps, uses: uses.length, unresolved, network, opened, text: document.body.innerText};
})()"""


def test_the_report_renders_in_chromium(tmp_path: Path) -> None:
    nav = load_map(find_config("maps/default_floor.yaml"))
    one = write_sample_run(tmp_path / "robot1.mcap", nav, "lobby", ["lab", "cafe", "office_3"], namespace="/robot1",
                           replan_at=[0], prefer_at=[1])
    two = write_sample_run(tmp_path / "robot2.mcap", nav, "lab", ["kitchen"], namespace="/robot2", error_at=[])
    out = tmp_path / "report.html"
    assert main(["report", str(one.path), str(two.path), "--out", str(out)]) == 0
    page = load(out, SCRIPT)
    assert page.errors == [], page.errors
    got = page.result
    assert [r["name"] for r in got["robots"]] == ["/robot1", "/robot2"]
    for robot in got["robots"]:
        assert [s for s in robot["sections"] if s in SECTIONS] == list(SECTIONS), robot
    assert len(got["maps"]) == 2  # the floor, and the floor after the crowd
    for m in got["maps"]:
        assert m["width"] > 0 and [m["width"], m["height"]] == m["declared"], m
    assert got["uses"] > 0 and got["unresolved"] == []
    assert got["network"] == []
    assert got["opened"] and min(got["opened"]) > 100  # the open panels are drawn, not collapsed to nothing
    text = " ".join(got["text"].split())
    assert " ".join(one.texts[0].split()) in text  # a known explanation, as the reader sees it
    assert " ".join(one.change_texts[0].split()) in text
    assert page.screenshot[:4] == b"\x89PNG"
