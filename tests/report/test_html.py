"""report.html is one self-contained page; the CLI writes it into the output folder."""

import base64
import json
import re

import pytest

from swarmrules.metrics import CHANNELS
from swarmrules.report import write_report
from swarmrules.report.html import FIGURES, animation_data, render_figures, render_html

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def written(tmp_path_factory, stochastic_case, record):
    out = tmp_path_factory.mktemp("report")
    _, _, judged = stochastic_case
    path = write_report(out, judged, record)
    return out, path, path.read_text(encoding="utf-8")


def test_all_files_written(written):
    out, path, _ = written
    assert path == out / "report.html"
    for name in FIGURES:
        assert (out / f"{name}.png").read_bytes().startswith(PNG)
    assert not list(out.glob(".*tmp*"))  # no temporary left behind


def test_page_needs_no_network(written):
    _, _, page = written
    assert not re.search(r"(src|href)\s*=\s*[\"'](?!data:)", page)  # only data URIs
    assert "http://" not in page and "https://" not in page
    assert "@import" not in page and "url(" not in page


def test_images_are_embedded(written):
    out, _, page = written
    uris = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(uris) == len(FIGURES)
    assert base64.b64decode(uris[0]) == (out / "tree.png").read_bytes()


def test_animation_data_is_inline_json(written, stochastic_case):
    _, _, page = written
    _, _, judged = stochastic_case
    raw = re.search(r'<script type="application/json" id="swarm-data">(.*?)</script>', page).group(
        1
    )
    data = json.loads(raw)
    assert data == json.loads(json.dumps(animation_data(judged)))
    assert data["frames"] == 31 and len(data["observed"][0]) == 2 * 10
    assert data["observed"][0][:2] == [round(v, 3) for v in judged.observation.positions[0, 0]]


def test_page_shows_verdict_and_alternatives(written, record):
    _, _, page = written
    assert '<span class="badge' in page and record["verdict"] in page
    # the alternatives table, then the channels table (a header and one row per channel)
    assert page.count("<tr>") == 1 + len(record["alternatives"]) + 1 + len(CHANNELS)
    assert "Which channels are reproduced" in page
    for c in record["fidelity"]["channels"]:
        assert f'<td>{c["channel"]}</td><td class="num">{100 * c["share"]:.1f}%</td>' in page
    for alt in record["alternatives"]:
        assert f"<code>{alt['tree']}</code>" in page
    assert 'id="play-button"' in page and 'id="frame-slider"' in page


def test_text_is_escaped(stochastic_case, record):
    _, _, judged = stochastic_case
    page = render_html(judged, record | {"input": "<b>x</b>.npz"}, {n: PNG for n in FIGURES})
    assert "<b>x</b>" not in page and "&lt;b&gt;x&lt;/b&gt;.npz" in page


def test_without_a_true_tree_only_the_extracted_one_is_drawn(stochastic_case, record):
    _, _, judged = stochastic_case
    pngs = render_figures(judged, record | {"true_tree": None})
    assert set(pngs) == set(FIGURES)
    page = render_html(judged, record | {"true_tree": None}, pngs)
    assert "True tree" not in page


# --- command line ----------------------------------------------------------------------


def test_extract_writes_the_report(cli, small_obs, tmp_path):
    out = tmp_path / "res"
    args = ("--generations", 3, "--population", 10, "--replicates", 2, "--confidence-seeds", 4)
    args += ("--grammar", "paper")
    code, stdout, err = cli("extract", small_obs, "--json", "-o", out, *args)
    assert code == 0, err
    record = json.loads(stdout)
    # a 3-generation search may miss: then the verdict must say so
    good = record["fidelity"]["level"] in ("exact", "faithful")
    assert (record["verdict_kind"] == "no good fit") == (not good)
    assert good or record["verdict"] == "no good fit"
    assert not good or record["verdict"] == "unique" or record["verdict"].startswith("ambiguous")
    assert record["alternatives"][0]["tree"] == record["tree"]
    assert record["confidence"]["seeds"] == 4
    assert record["report"] == str(out / "report.html")
    saved = json.loads((out / "result.json").read_text())
    assert saved["verdict"] == record["verdict"] and saved["fidelity"] == record["fidelity"]
    assert saved["alternatives"] == record["alternatives"]
    assert (out / "report.html").exists() and (out / "metrics.png").exists()
    # the world of the file (simulate stores it) in result.json and in the report's table
    assert saved["world"]["speed"] == {
        "value": 1.0,
        "unit": "m/s",
        "how": "from the file",
        "confidence": "exact",
    }
    page = (out / "report.html").read_text()
    assert "<h2>The observed world</h2>" in page
    assert '<td>radius</td><td class="num">0.25 m</td><td>exact</td>' in page


def test_text_output_and_no_report(cli, small_obs, tmp_path):
    out = tmp_path / "res"
    args = ("--generations", 2, "--population", 10, "--replicates", 2, "--alternatives", 3)
    args += ("--grammar", "paper")
    code, stdout, err = cli("extract", small_obs, "-o", out, "--no-report", *args)
    assert code == 0, err
    assert "verdict:" in stdout and "fidelity:" in stdout and "report:" not in stdout
    assert (out / "result.json").exists() and not (out / "report.html").exists()
    assert len(json.loads((out / "result.json").read_text())["alternatives"]) <= 3


def test_one_confidence_seed_is_a_usage_error(cli, small_obs):
    code, _, err = cli(
        "extract", small_obs, "--generations", 1, "--replicates", 2, "--confidence-seeds", 1
    )
    assert code == 2 and err.startswith("error: ") and "at least 2" in err
