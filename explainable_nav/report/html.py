"""The run report as one self-contained HTML page: inline CSS, each map an inline PNG once, routes
as inline SVG over it, no script, nothing fetched (it works from a USB stick, offline).

Each distinct map is one ``<image>`` in a hidden SVG's ``<defs>``; every panel is an ``<svg>``
that ``<use>``s it, cropped to the map, with its route drawn on top, so a map re-used by 360
plans costs its bytes once. Long runs are folded: plans and timeline lines in pages of
:data:`PLANS_PER_PAGE` / :data:`EVENTS_PER_PAGE`, each a ``<details>``, the first one open.
"""

from __future__ import annotations

import base64
import html
from datetime import datetime, timezone
from typing import Callable, Iterable, Sequence

from explainable_nav.navigation.pictures import FULL_SPEED, GREYED, HIGHLIGHT, SLOW_SPEED
from explainable_nav.report.maps import MapPicture, draw
from explainable_nav.report.data import ChangeView, Event, PlanView, Run, Segment, Summary

PLANS_PER_PAGE = 25
EVENTS_PER_PAGE = 200
#: The sections every robot has, in page order (the browser test checks them).
SECTIONS = ("summary", "timeline", "plans", "changes", "maps")

CSS = """
body{font:15px/1.45 system-ui,sans-serif;margin:0 auto;max-width:1180px;padding:0 18px 40px;color:#1b1b1b}
h1{margin:18px 0 4px}h2{border-bottom:2px solid #335;padding-bottom:3px;margin-top:34px}
table{border-collapse:collapse;margin:6px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;
vertical-align:top}th{background:#eef}td.n{text-align:right;font-variant-numeric:tabular-nums}
.warn{background:#fff3cd;border:1px solid #e0b400;padding:6px 10px}.ending{color:#444}
details{margin:4px 0}summary{cursor:pointer}details.plan,details.change{border:1px solid #ddd;
padding:4px 10px;border-radius:4px}.panels{display:flex;flex-wrap:wrap;gap:10px}
figure{margin:4px 0;width:360px}figure.wide{width:500px}figure svg{width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:13px}.words{white-space:pre-wrap;background:#f6f6fb;border-left:4px solid #335;
padding:6px 10px;margin:6px 0}.kind{font-weight:600;white-space:nowrap}.k-error{color:#b00}
.k-re-plan{color:#a55a00}.k-preference{color:#5e3c99}.k-end{color:#555}.when{white-space:nowrap;color:#555}
.unproven{color:#b00}.key span{display:inline-block;width:28px;height:5px;margin:0 4px 3px 12px}
img.map{max-width:100%;border:1px solid #ddd}
"""


def write_report(runs: Sequence[Run], title: str = "Run report",
                 pictures: Callable[..., MapPicture] = draw) -> str:
    """The page for ``runs`` (one section per robot); each map drawn once by ``pictures``."""
    drawn: dict[str, MapPicture] = {}
    for run in runs:
        for key, m in run.maps.items():
            if key not in drawn:
                drawn[key] = pictures(m)
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width,initial-scale=1">',
           f"<title>{_e(title)}</title><style>{CSS}</style></head><body>", _defs(drawn),
           f"<h1>{_e(title)}</h1>", _overview(runs)]
    for i, run in enumerate(runs, 1):
        out.append(_robot(run, i, drawn))
    out.append("</body></html>")
    return "\n".join(out)


# --- the page's parts ---------------------------------------------------------------------------

def _defs(drawn: dict[str, MapPicture]) -> str:
    images = "".join(
        f'<image id="map-{key}" width="{p.width}" height="{p.height}" '
        f'href="data:image/png;base64,{base64.b64encode(p.png).decode()}"/>' for key, p in drawn.items())
    return f'<svg width="0" height="0" style="position:absolute" aria-hidden="true"><defs>{images}</defs></svg>'


SUMMARY_COLUMNS = ("goals", "distance (m)", "explanations", "changes of plan", "corrections", "unproven answers",
                   "errors")


def _summary_cells(s: Summary) -> str:
    values = (s.goals, f"{s.distance:.1f}", s.explanations, s.changes, s.corrections, s.unproven, s.errors)
    return "".join(f'<td class="n">{v}</td>' for v in values)


def _overview(runs: Sequence[Run]) -> str:
    rows = []
    for i, run in enumerate(runs, 1):
        rows.append(f'<tr><td><a href="#robot-{i}">{_e(run.name)}</a></td>{_summary_cells(run.summary)}'
                    f'<td>{_e(_span(run))}</td></tr>')
    if len(runs) > 1:
        total = Summary(*(sum(getattr(r.summary, f) for r in runs) for f in Summary.__dataclass_fields__))
        rows.append(f"<tr><th>all robots</th>{_summary_cells(total)}<td></td></tr>")
    head = "".join(f"<th>{c}</th>" for c in ("robot", *SUMMARY_COLUMNS, "recorded"))
    files = sorted({f for r in runs for f in r.files})
    cut = [r for r in runs if r.truncated]
    warn = "".join(f'<p class="warn">{_e(r.name)}: {_e(r.ending)}</p>' for r in cut)
    return (f'<section id="summary" data-section="summary"><h2>Summary</h2>'
            f"<p>{len(runs)} robot(s) from {', '.join(_e(f) for f in files)}. Distance: the route of each "
            f"goal's last plan. Corrections: priorities a user set through the prefer service. Unproven "
            f"answers: alternatives the solver did not prove optimal (time limit).</p>{warn}"
            f"<table><tr>{head}</tr>{''.join(rows)}</table></section>")


def _span(run: Run) -> str:
    return f"{_wall(run.start_ns)} – {_wall(run.end_ns)} UTC ({(run.end_ns - run.start_ns) / 1e9:.0f} s)"


def _robot(run: Run, i: int, drawn: dict[str, MapPicture]) -> str:
    rid = f"robot-{i}"
    ending_class = "warn" if run.truncated else "ending"
    parts = [f'<section class="robot" id="{rid}" data-robot="{_e(run.name)}"><h2>Robot {_e(run.name)}</h2>',
             f'<p>{run.messages} messages from {", ".join(_e(f) for f in run.files)}, {_e(_span(run))}.</p>',
             f'<p class="{ending_class}">{_e(run.ending[0].upper() + run.ending[1:])}.</p>',
             f'<div data-section="summary"><table><tr>{"".join(f"<th>{c}</th>" for c in SUMMARY_COLUMNS)}</tr>'
             f"<tr>{_summary_cells(run.summary)}</tr></table></div>",
             _timeline(run, rid), _plans(run, rid, drawn), _changes(run, rid, drawn), _maps(run, drawn),
             "</section>"]
    return "\n".join(parts)


def _pages(items: Sequence, size: int, what: str, render: Callable[[object], str]) -> str:
    """Items in pages of ``size``, each folded in a ``<details>``; the first page open."""
    if len(items) <= size:
        return "".join(render(x) for x in items)
    out = []
    for k in range(0, len(items), size):
        chunk = items[k:k + size]
        opened = " open" if k == 0 else ""
        out.append(f'<details class="page"{opened}><summary>{what} {k + 1}–{k + len(chunk)} of {len(items)}'
                   f"</summary>{''.join(render(x) for x in chunk)}</details>")
    return "".join(out)


def _timeline(run: Run, rid: str) -> str:
    def row(e: Event) -> str:
        text = _e(e.text)
        if e.anchor:
            text = f'<a href="#{rid}-{e.anchor}">{text}</a>'
        return (f'<tr><td class="when" title="{_wall(e.stamp_ns)} UTC">{_offset(e.stamp_ns, run.start_ns)}</td>'
                f'<td class="kind k-{e.kind.replace(" ", "-")}">{_e(e.kind)}</td><td>{text}</td></tr>')

    def page(chunk: object) -> str:
        return f"<table><tr><th>when</th><th>what</th><th></th></tr>{''.join(row(e) for e in chunk)}</table>"

    chunks = [run.events[k:k + EVENTS_PER_PAGE] for k in range(0, len(run.events), EVENTS_PER_PAGE)] or [[]]
    body = page(chunks[0]) if len(chunks) == 1 else "".join(
        f'<details class="page"{" open" if k == 0 else ""}><summary>events {k * EVENTS_PER_PAGE + 1}–'
        f"{k * EVENTS_PER_PAGE + len(c)} of {len(run.events)}</summary>{page(c)}</details>"
        for k, c in enumerate(chunks))
    return (f'<section data-section="timeline"><h3>Timeline</h3><p>Goals, plans, re-plans, questions to the '
            f"services and their answers, changes of priorities, errors; times from the start of the "
            f"recording (hover for the UTC time).</p>{body}</section>")


def _key() -> str:
    keys = ((FULL_SPEED, "route at full speed"), (SLOW_SPEED, "at a slower speed"), (GREYED, "old route"),
            (HIGHLIGHT, "changed on the old route"))
    return '<p class="key">' + "".join(f'<span style="background:{c}"></span>{w}' for c, w in keys) + "</p>"


def _plans(run: Run, rid: str, drawn: dict[str, MapPicture]) -> str:
    def one(p: PlanView) -> str:
        opened = " open" if p is run.plans[0] else ""
        what = "explain service answer" if p.answer else "plan"
        head = (f"{_offset(p.stamp_ns, run.start_ns)} · {what} {p.plan_id}: {_e(p.start)} → "
                f"{_e(p.goal or 'patrol')}" + (f" · {p.distance:.1f} m" if p.distance is not None else ""))
        figures = "".join(_figure(drawn, p.map_key, r.name + ("" if r.proven else
                                  f" (not proven optimal, gap {_gap(r.gap)})"), r.route,
                                  [(r.segments, "route")], p.ends, "" if r.proven else "unproven")
                          for r in p.routes)
        header = "".join(f"<th>{_e(r.name)}</th>" for r in p.routes)
        rows = "".join(f"<tr><td>{_e(label)}</td>{''.join(f'<td class=n>{_e(v)}</td>' for v in values)}</tr>"
                       for label, values in zip(p.qa_names, p.qa_values))
        words = _e(p.text) if p.text else "(no words recorded: give the explainer's recording too)"
        notes = "".join(f"<li>{_e(n)}</li>" for n in p.notes)
        return (f'<details class="plan" id="{rid}-{p.anchor}"{opened}><summary>{head}</summary>'
                f'<div class="panels">{figures}</div><div class="words">{words}</div>'
                f"<table><tr><th>quality</th>{header}</tr>{rows}</table>"
                + (f"<ul>{notes}</ul>" if notes else "") + "</details>")

    body = _pages(run.plans, PLANS_PER_PAGE, "plans", one) if run.plans else "<p>No plan was recorded.</p>"
    return (f'<section data-section="plans"><h3>Plans ({len(run.plans)})</h3><p>For each plan: the robot\'s '
            f"route and each alternative it considered, what it said, and the quality of each.</p>{_key()}"
            f"{body}</section>")


def _changes(run: Run, rid: str, drawn: dict[str, MapPicture]) -> str:
    def one(c: ChangeView) -> str:
        old = _figure(drawn, c.old_map_key, f"before: plan {c.previous_plan_id}", c.old_route,
                      [(c.changed, "changed"), (c.old_segments, "route")], (), "", wide=True)
        new = _figure(drawn, c.new_map_key, f"after: plan {c.new_plan_id}", c.new_route,
                      [(c.changed, "changed"), (c.old_segments, "old"), (c.new_segments, "route")], (), "",
                      wide=True)
        return (f'<details class="change" id="{rid}-{c.anchor}" open><summary>{_offset(c.stamp_ns, run.start_ns)}'
                f" · plan {c.previous_plan_id} → {c.new_plan_id} ({_e(c.reason)})</summary>"
                f'<div class="panels">{old}{new}</div><div class="words">'
                f"{_e(c.text) if c.text else '(no words recorded)'}</div></details>")

    body = _pages(run.changes, PLANS_PER_PAGE, "changes", one) if run.changes else \
        "<p>The robot did not change a plan it had announced.</p>"
    return f'<section data-section="changes"><h3>Changes of plan ({len(run.changes)})</h3>{body}</section>'


def _maps(run: Run, drawn: dict[str, MapPicture]) -> str:
    shown = "".join(f'<figure class="wide"><svg viewBox="0 0 {drawn[k].width} {drawn[k].height}" role="img" '
                    f'aria-label="map {k}"><use href="#map-{k}"/></svg><figcaption>map {k}: {len(m.locations)} '
                    f"locations, {len(m.corridors)} corridors{_lattice_key(m)}</figcaption></figure>"
                    for k, m in run.maps.items() if k in drawn)
    return (f'<section data-section="maps"><h3>Maps ({len(run.maps)})</h3><p>Each map the planner used, with its '
            f'legend (areas, obstacles).</p><div class="panels">{shown or "<p>No map was recorded.</p>"}</div>'
            "</section>")


def _lattice_key(m) -> str:
    from explainable_nav.report.maps import MAX_SINGLY_DRAWN

    if len(m.corridors) <= MAX_SINGLY_DRAWN:
        return ""
    return " (drawn as a lattice: corridors coloured by their obstacles)"


# --- drawing -----------------------------------------------------------------------------------

STYLES = {"route": None, "old": f'stroke="{GREYED}" stroke-width="7" stroke-dasharray="9 6" opacity="0.8"',
          "changed": f'stroke="{HIGHLIGHT}" stroke-width="13" opacity="0.45"'}


def _figure(drawn: dict[str, MapPicture], key: str | None, name: str, route: str, layers: Iterable[tuple[Sequence[Segment], str]],
            ends: Sequence[tuple[str, float, float]], css: str, wide: bool = False) -> str:
    cls = "wide" if wide else ""
    caption = f'<figcaption class="{css}"><b>{_e(name)}</b><br>{_e(route)}</figcaption>'
    picture = drawn.get(key) if key else None
    if picture is None:
        return f'<figure class="{cls}">{caption}<p>(no map recorded for it)</p></figure>'
    left, top, width, height = picture.box
    drawing = []
    for segments, style in layers:
        drawing += _lines(picture, segments, style)
    for label, x, y in ends:
        px, py = picture.pixel(x, y)
        drawing.append(f'<circle cx="{px:.1f}" cy="{py:.1f}" r="11" fill="none" stroke="#000" stroke-width="2"/>'
                       f'<text x="{px:.1f}" y="{py - 15:.1f}" text-anchor="middle" font-size="15" '
                       f'font-weight="bold">{_e(label)}</text>')
    return (f'<figure class="{cls}"><svg viewBox="{left:.1f} {top:.1f} {width:.1f} {height:.1f}" role="img" '
            f'aria-label="{_e(name)}"><use href="#map-{key}"/>{"".join(drawing)}</svg>{caption}'
            "</figure>")


def _lines(picture: MapPicture, segments: Sequence[Segment], style: str) -> list[str]:
    """Consecutive legs at one speed as one polyline (a lattice route has hundreds of legs)."""
    out: list[str] = []
    run: list[tuple[float, float]] = []
    fast = True

    def flush() -> None:
        if len(run) > 1:
            attrs = STYLES[style] or (f'stroke="{FULL_SPEED if fast else SLOW_SPEED}" stroke-width="5"')
            points = " ".join(f"{x:.1f},{y:.1f}" for x, y in run)
            out.append(f'<polyline points="{points}" fill="none" stroke-linecap="round" stroke-linejoin="round" '
                       f"{attrs}/>")

    for s in segments:
        a, b = picture.pixel(s.x0, s.y0), picture.pixel(s.x1, s.y1)
        if run and (s.fast != fast or abs(run[-1][0] - a[0]) > 0.05 or abs(run[-1][1] - a[1]) > 0.05):
            flush()
            run = []
        if not run:
            run, fast = [a], s.fast
        run.append(b)
    flush()
    return out


def _gap(gap: float) -> str:
    return "unknown" if gap == float("inf") else f"{gap:.1%}"


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _wall(stamp_ns: int) -> str:
    return datetime.fromtimestamp(stamp_ns / 1e9, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S")


def _offset(stamp_ns: int, start_ns: int) -> str:
    seconds = (stamp_ns - start_ns) / 1e9
    minutes, s = divmod(seconds, 60)
    return f"+{int(minutes)}:{s:04.1f}" if minutes else f"+{s:.1f} s"
