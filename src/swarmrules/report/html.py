"""report.html: one self-contained page (no network access needed) and its PNG figures.

Figures are embedded as base64 data URIs and also written beside the page; the
animation is inline JavaScript drawing an inline JSON of positions on two canvases
(observed red, re-simulated green). The page logs nothing to the console; it exposes
its animation state on ``<html data-frame=… data-playing=…>`` so a headless browser can
check that it plays.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from swarmrules.observation import atomic_write
from swarmrules.report import figures
from swarmrules.report.confidence import Assessment, verdict_kind
from swarmrules.report.fidelity import NOT_REPRODUCED
from swarmrules.search.extended import NOISE_SETS, NOISE_WIDTH, width
from swarmrules.trees import parse_tree
from swarmrules.trees.extended import parse_node
from swarmrules.world.record import world_rows

__all__ = [
    "EXTENDED_FIGURES",
    "FIGURES",
    "animation_data",
    "render_figures",
    "render_html",
    "write_report",
]

FIGURES = ("tree", "snapshots", "learning_curve", "metrics", "alternatives")
EXTENDED_FIGURES = FIGURES + ("fit_by_size",)  # the extended grammar's report
FPS = 10  # animation frames per second of the page


def render_figures(assessment: Assessment, record: dict) -> dict[str, bytes]:
    """PNG bytes of every figure, by name (FIGURES, or EXTENDED_FIGURES for the
    extended grammar)."""
    a, sim = assessment, assessment.sim
    extended = record.get("grammar") == "extended"
    true = record.get("true_tree")
    true = (parse_node if extended else parse_tree)(true) if true else None
    obs = a.observation.positions
    channels = figures.draw_channels(
        a.observed_metrics, a.run_metrics, sim.tick, names=a.channels, frames=a.metric_frames
    )
    out = {
        "tree": figures.png_bytes(figures.draw_trees(a.confidence.chosen, true)),
        "snapshots": figures.png_bytes(
            figures.draw_snapshots(obs, a.run_positions, sim.arena, sim.radius, sim.tick)
        ),
        "learning_curve": figures.png_bytes(figures.draw_learning_curve(record["history"])),
        "metrics": figures.png_bytes(channels),
        "alternatives": figures.png_bytes(figures.draw_alternatives(a.confidence.alternatives)),
    }
    if extended:
        chosen = a.confidence.alternatives[0].complexity
        fit = figures.draw_fit_by_size(record["fit_by_size"], chosen, fit_margins(record))
        out["fit_by_size"] = figures.png_bytes(fit)
    return out


def animation_data(assessment: Assessment) -> dict:
    """Positions per frame, flattened to [x0, y0, x1, y1, …], rounded to the millimetre."""
    sim = assessment.sim

    def frames(pos):  # tolist: Python floats at once, the values float(v) gives
        return [[round(v, 3) for v in frame.ravel().tolist()] for frame in pos]

    return {
        "arena": list(sim.arena),
        "radius": sim.radius,
        "dt": sim.tick,
        "fps": FPS,
        "frames": int(min(len(assessment.observation.positions), len(assessment.run_positions))),
        "observed": frames(assessment.observation.positions),
        "simulated": frames(assessment.run_positions),
    }


# --- HTML pieces -------------------------------------------------------------------

_E = html.escape

_CSS = """
body { font-family: system-ui, sans-serif; margin: 0 auto; max-width: 1100px; padding: 1em 2em;
       color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ddd; padding-bottom: 0.2em; }
code, .tree { font-family: ui-monospace, monospace; }
.tree { font-size: 1.25em; }
.badge { display: inline-block; padding: 0.25em 0.7em; border-radius: 0.4em; color: white;
         font-weight: bold; }
.unique { background: #2ca02c; } .ambiguous { background: #ff7f0e; }
.untested { background: #7f7f7f; } .nofit { background: #d62728; }
img { max-width: 100%; }
table { border-collapse: collapse; margin: 0.5em 0; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.anim { display: flex; gap: 1.5em; flex-wrap: wrap; }
.anim figure { margin: 0; } canvas { border: 1px solid #999; background: #fafafa; }
figcaption { text-align: center; font-weight: bold; }
.controls { margin: 0.6em 0; display: flex; gap: 1em; align-items: center; }
.controls input[type=range] { width: 420px; }
.obs { color: #d62728; } .sim { color: #2ca02c; }
.small { color: #666; font-size: 0.9em; }
"""

# The animation. No console output: the browser test treats any console line as a fault.
_JS = """
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("swarm-data").textContent);
  const root = document.documentElement;
  const slider = document.getElementById("frame-slider");
  const label = document.getElementById("frame-label");
  const button = document.getElementById("play-button");
  const TRAIL = 8;
  const panels = [["observed", "#d62728"], ["simulated", "#2ca02c"]].map(function (p) {
    const canvas = document.getElementById("canvas-" + p[0]);
    return { ctx: canvas.getContext("2d"), canvas: canvas, frames: data[p[0]], color: p[1] };
  });
  let frame = 0, steps = 0, timer = null;

  function drawPanel(p, f) {
    const w = p.canvas.width, h = p.canvas.height, ctx = p.ctx;
    const sx = w / data.arena[0], sy = h / data.arena[1];
    const X = function (x) { return x * sx; }, Y = function (y) { return h - y * sy; };
    ctx.clearRect(0, 0, w, h);
    ctx.strokeStyle = p.color; ctx.globalAlpha = 0.35; ctx.lineWidth = 1;
    const first = Math.max(0, f - TRAIL), n = p.frames[f].length / 2;
    for (let a = 0; a < n; a++) {
      ctx.beginPath();
      for (let g = first; g <= f; g++) {
        const x = X(p.frames[g][2 * a]), y = Y(p.frames[g][2 * a + 1]);
        if (g === first) { ctx.moveTo(x, y); } else { ctx.lineTo(x, y); }
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 0.9; ctx.fillStyle = p.color; ctx.strokeStyle = "#000";
    const r = Math.max(2, data.radius * sx);
    for (let a = 0; a < n; a++) {
      ctx.beginPath();
      ctx.arc(X(p.frames[f][2 * a]), Y(p.frames[f][2 * a + 1]), r, 0, 2 * Math.PI);
      ctx.fill(); ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  function draw(f) {
    panels.forEach(function (p) { drawPanel(p, f); });
    slider.value = f;
    label.textContent = "t = " + (f * data.dt).toFixed(1) + " s (frame " + f + " of " +
      (data.frames - 1) + ")";
    root.dataset.frame = String(f);
    root.dataset.steps = String(steps);
  }

  function step() { frame = (frame + 1) % data.frames; steps += 1; draw(frame); }
  function play() {
    if (timer === null) { timer = setInterval(step, 1000 / data.fps); }
    button.textContent = "Pause"; root.dataset.playing = "true";
  }
  function pause() {
    if (timer !== null) { clearInterval(timer); timer = null; }
    button.textContent = "Play"; root.dataset.playing = "false";
  }

  slider.max = String(data.frames - 1);
  button.addEventListener("click", function () {
    if (timer === null) { play(); } else { pause(); }
  });
  slider.addEventListener("input", function () {
    pause(); frame = Number(slider.value); draw(frame);
  });
  draw(0);
  play();
})();
"""


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{_E(alt)}">'


def _num(value, digits: int = 4) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def _header(record: dict) -> str:
    v = record["verdict"]
    kind = verdict_kind(v).replace("no good fit", "nofit")
    true = record.get("true_tree")
    lines = [
        "<h1>swarmrules report</h1>",
        f'<p>Extracted tree: <span class="tree sim">{_E(record["tree"])}</span></p>',
        _paper_notation(record),
        f'<p>True tree: <span class="tree obs">{_E(true)}</span></p>' if true else "",
        f'<p><span class="badge {kind}">{_E(v)}</span> {_E(record["verdict_explanation"])}.</p>',
        f"<p>Behavioural fidelity: {_E(record['fidelity']['words'])}.</p>",
        _one_run(record),
        f'<p class="small">Input <code>{_E(str(record.get("input", "")))}</code> · fitness '
        f"{record['fitness']:.4f} · {record['evaluations']} distinct trees simulated · "
        f"{record['seconds']:.2f} s</p>",
    ]
    return "\n".join(x for x in lines if x)


def _one_run(record: dict) -> str:
    """The extended grammar's fidelity on one run from frame 1 (the paper's measure)."""
    if "fidelity_one_run" not in record:
        return ""
    words = record["fidelity_one_run"]["words"]
    return f"<p>On one run from frame 1 (no windows): {_E(words)}.</p>"


def _paper_notation(record: dict) -> str:
    """For the extended grammar: the tree's grammar, and its paper form when it has one."""
    if record.get("grammar") != "extended":
        return ""
    paper = record.get("paper_tree")
    line = (
        f"In the paper's grammar: <code>{_E(paper)}</code>. "
        if paper
        else "Not a tree of the paper's grammar. "
    )
    return (
        f'<p class="small">{line}The simplest tree scoring within the seed noise of the '
        f"best, <code>{_E(record['best_tree'])}</code> ({record['best_fitness']:.4f}; "
        f"seed noise {record['seed_noise']:.4f}).</p>"
    )


def _windows_note(record: dict) -> str:
    if record.get("grammar") != "extended" or not record.get("window"):
        return ""
    return (
        f'<p class="small">As the search scores them: windows of {record["window"]} ticks, '
        "each run restarted from the observed positions, headings and last steps (the "
        "first from frame 0 when the tracker gives every heading there); the lines "
        "break where a window starts. The pictures above are one free run from frame 1.</p>"
    )


def fit_margins(record: dict) -> list[float]:
    """How far above the best score each complexity's tree may lie and be chosen (the
    rule of ``choose``, with the best tree's own spread for both): ``width`` of its bits
    below the best tree's standard errors of the difference, ``width(0)`` at or above."""
    rows = record["fit_by_size"]
    top = min(rows, key=lambda r: r["fitness"])["complexity"]
    se = record["seed_noise"] * (2.0 / NOISE_SETS) ** 0.5
    return [width(max(top - r["complexity"], 0)) * se for r in rows]


def _fit_by_size(record: dict, fig: dict) -> str:
    if record.get("grammar") != "extended":
        return ""
    rows = "".join(
        f'<tr><td class="num">{r["complexity"]}</td><td class="num">{r["fitness"]:.4f}</td>'
        f"<td><code>{_E(r['tree'])}</code></td></tr>"
        for r in record["fit_by_size"]
    )
    head = "<tr><th>complexity</th><th>best score</th><th>tree</th></tr>"
    note = (
        '<p class="small">Complexity: one per node plus the bits naming each parameter\'s '
        "value. The answer is the simplest tree whose mean score on fresh seed sets no "
        f"candidate beats by more than {NOISE_WIDTH:g} standard errors of the difference, "
        "widened for a rival with more bits (a Bonferroni share per bit: "
        f"{width(1):.2f} at one bit more, {width(4):.2f} at four). The band: the best tree's "
        "spread for both; a tree with a spread of its own gets more.</p>"
    )
    return f"<h2>Fit against complexity</h2>{fig['fit_by_size']}{note}<table>{head}{rows}</table>"


def _animation(assessment: Assessment) -> str:
    w, h = assessment.sim.arena
    cw = 400
    ch = max(50, round(cw * h / w))
    data = json.dumps(animation_data(assessment), separators=(",", ":")).replace("</", "<\\/")
    canvases = "".join(
        f'<figure><figcaption class="{cls}">{title}</figcaption>'
        f'<canvas id="canvas-{key}" width="{cw}" height="{ch}"></canvas></figure>'
        for key, cls, title in (
            ("observed", "obs", "observed"),
            ("simulated", "sim", "extracted tree, re-simulated"),
        )
    )
    return (
        '<h2>Observed and re-simulated swarm</h2><div class="anim">'
        f"{canvases}</div>"
        '<div class="controls"><button id="play-button" type="button">Pause</button>'
        '<input id="frame-slider" type="range" min="0" max="0" value="0" step="1">'
        '<span id="frame-label"></span></div>'
        f'<script type="application/json" id="swarm-data">{data}</script>'
    )


def _status(alt: dict, index: int) -> str:
    if index == 0:
        return "chosen"
    if alt["same_motion"]:
        return "same motion"
    if alt.get("set_aside"):
        return "more complex, not clearly better"
    return "distinguishable" if alt["distinguishable"] else "within seed noise"


def _settled(alt: dict, conf: dict) -> str:
    """ " (n = k)" for an alternative the sequential verdict settled after k seed sets."""
    k = alt.get("seed_sets", conf["seeds"])
    return f" (n = {k}, settled)" if k < conf["seeds"] else ""


def _alternatives_table(record: dict) -> str:
    conf = record["confidence"]
    head = (
        "<tr><th>#</th><th>tree</th><th>fitness in search</th>"
        f"<th>fresh seeds: mean ± sd (n = {conf['seeds']})</th>"
        "<th>gap to chosen ± SE</th><th>seed noise of the gap</th><th>status</th></tr>"
    )
    rows = []
    for i, alt in enumerate(record["alternatives"]):
        gap = "" if i == 0 else f"{alt['gap']:+.4f} ± {alt['gap_se']:.4f}"
        noise = "" if i == 0 else f"{alt['noise']:.4f}"
        rows.append(
            f"<tr><td>{i + 1}</td><td><code>{_E(alt['tree'])}</code></td>"
            f'<td class="num">{_num(alt["search_fitness"])}</td>'
            f'<td class="num">{alt["mean"]:.4f} ± {alt["sd"]:.4f}{_settled(alt, conf)}</td>'
            f'<td class="num">{gap}</td><td class="num">{noise}</td>'
            f"<td>{_status(alt, i)}</td></tr>"
        )
    same = record.get("equivalent_trees") or []
    note = (
        f"<p>Trees with exactly the same motion as the chosen one: "
        f"{', '.join(f'<code>{_E(t)}</code>' for t in same)}.</p>"
        if same
        else ""
    )
    rule = (
        f'<p class="small">Each tree was re-simulated on {conf["seeds"]} fresh seed sets '
        f"({conf['replicates']} runs each) and scored as in the search. Rule: "
        f"{_E(conf['rule'])}.</p>"
    )
    return f"<table>{head}{''.join(rows)}</table>{note}{rule}"


def _channels_table(record: dict) -> str:
    """Each metric channel's share of the observation's distance to the tree's runs."""
    fid = record["fidelity"]
    channels = fid.get("channels") or []
    if not channels:
        return ""
    head = (
        "<tr><th>channel</th><th>share of the distance</th><th>observation to runs</th>"
        "<th>between runs</th><th>ratio</th><th>reproduced</th></tr>"
    )
    rows = "".join(
        f"<tr><td>{_E(c['channel'])}</td>"
        f'<td class="num">{100 * c["share"]:.1f}%</td>'
        f'<td class="num">{c["to_observation"]:.4f}</td>'
        f'<td class="num">{c["between_runs"]:.4f}</td>'
        f'<td class="num">{_num(c["ratio"], 2)}</td>'
        f"<td>{'yes' if c['reproduced'] else '<b>no</b>'}</td></tr>"
        for c in channels
    )
    note = (
        '<p class="small">Root mean squared normalised distance per channel, over the '
        "fresh runs of the chosen tree; a channel is not reproduced when the observation "
        f"is more than {NOT_REPRODUCED:g} times further from the runs than they are from "
        "each other.</p>"
    )
    return f"<h2>Which channels are reproduced</h2><table>{head}{rows}</table>{note}"


def _world_table(record: dict) -> str:
    """The observed world: value, how it was obtained, confidence (docs/model.md)."""
    if not record.get("world"):
        return ""
    head = "<tr><th>value</th><th></th><th>confidence</th><th>how obtained</th></tr>"
    rows = "".join(
        f'<tr><td>{_E(n)}</td><td class="num">{_E(v)}</td><td>{_E(c)}</td><td>{_E(h)}</td></tr>'
        for n, v, c, h in world_rows(record["world"])
    )
    return f"<h2>The observed world</h2><table>{head}{rows}</table>"


def _details(record: dict) -> str:
    keep = ("search", "sim", "channels", "window", "actions", "conditions")
    keep += ("versions", "warnings", "fidelity", "tracking")
    text = json.dumps({k: record[k] for k in keep if k in record}, indent=2)
    return f"<details><summary>Run details</summary><pre>{_E(text)}</pre></details>"


def render_html(assessment: Assessment, record: dict, pngs: dict[str, bytes]) -> str:
    """The whole page as one string."""
    fig = {name: _img(png, name.replace("_", " ")) for name, png in pngs.items()}
    body = [
        _header(record),
        "<h2>The tree</h2>",
        fig["tree"],
        _fit_by_size(record, fig),
        _animation(assessment),
        "<h2>Snapshots</h2>",
        fig["snapshots"],
        "<h2>Alternatives and confidence</h2>",
        _alternatives_table(record),
        _channels_table(record),
        fig["alternatives"],
        "<h2>Learning curve</h2>",
        fig["learning_curve"],
        "<h2>Swarm metrics, observed and extracted</h2>",
        _windows_note(record),
        fig["metrics"],
        _world_table(record),
        _details(record),
    ]
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>swarmrules report: {_E(record['tree'])}</title><style>{_CSS}</style></head>"
        f"<body>\n{chr(10).join(body)}\n<script>{_JS}</script>\n</body></html>\n"
    )


def write_report(out: Path, assessment: Assessment, record: dict) -> Path:
    """Write the figures (PNG) and report.html into `out`; each file appears whole."""
    out = Path(out)
    pngs = render_figures(assessment, record)
    for name, png in pngs.items():
        atomic_write(out / f"{name}.png", lambda f, png=png: f.write(png))
    page = render_html(assessment, record, pngs).encode("utf-8")
    return atomic_write(out / "report.html", lambda f: f.write(page))
