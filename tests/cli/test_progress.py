"""Progress bars: on stderr when it is a terminal, never with --quiet or off a terminal,
and never in the way of --json on stdout."""

import io
import json
import sys

from swarmrules.cli.main import main


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _extract(monkeypatch, capsys, obs, stderr, *extra):
    monkeypatch.setattr(sys, "stderr", stderr)
    argv = ["extract", str(obs), "--json", "--generations", "3", "--confidence-seeds", "2"]
    argv += ["--grammar", "paper"]
    code = main([*argv, *extra])
    out = capsys.readouterr().out
    assert code == 0
    record = json.loads(out)  # stdout is one JSON object, bars or not
    return record, stderr.getvalue()


def test_bars_for_the_search_and_the_verdict_on_a_terminal(monkeypatch, capsys, small_obs):
    record, err = _extract(monkeypatch, capsys, small_obs, Terminal())
    assert "extract:" in err and "/3 [" in err  # a step per generation, with an ETA
    assert "verdict:" in err and "/2 [" in err  # a step per fresh seed set
    assert record["tree"].startswith("sequence(")


def test_no_bars_with_quiet_and_the_same_record(monkeypatch, capsys, small_obs):
    loud, _ = _extract(monkeypatch, capsys, small_obs, Terminal())
    record, err = _extract(monkeypatch, capsys, small_obs, Terminal(), "--quiet")
    assert "extract:" not in err and "verdict:" not in err
    for key in ("seconds", "timings"):
        loud.pop(key), record.pop(key)
    assert record == loud


def test_no_bars_off_a_terminal(monkeypatch, capsys, small_obs):
    _, err = _extract(monkeypatch, capsys, small_obs, io.StringIO())
    assert "extract:" not in err and "verdict:" not in err
