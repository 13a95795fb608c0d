"""Complexity measurement (the paper's Table 3) and ``reconkin compare``."""

import json

import pytest

from reconkin import complexity
from reconkin.cli import main


def test_sizes_of_the_unified_model():
    v = complexity.sizes("gkm", "vector")
    ne = complexity.sizes("gkm", "newton-euler")
    for s in (v, ne):
        assert s["ops_cse"] < s["ops_simplified"] < s["ops_raw"]
    assert v["nonzero"] == 33 and ne["nonzero"] == 34


@pytest.mark.parametrize("target", ["gkm", "pa10-6c", "cnc-fig1b"])
def test_methods_agree_through_eq21(target):
    assert complexity.agreement(target, n_points=16) < 1e-8


def test_run_once_measures():
    r = complexity.run_once("gkm", "vector", "sympy")
    assert r["derive_s"] > 0 and r["simplify_s"] > 0 and r["python_peak_mb"] > 0
    assert r["total_s"] == pytest.approx(r["derive_s"] + r["simplify_s"])


def test_compare_json_and_reports(tmp_path, capsys):
    md = tmp_path / "cnc.md"
    assert main(["compare", "cnc-fig1b", "--repeat", "1", "--json", "--report", str(md)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["results"]["sympy"]) == {"vector", "newton-euler"}
    assert out["results"]["sympy"]["vector"]["total_s"]["n"] == 1
    assert out["agreement"] < 1e-8
    text = md.read_text()
    assert "Maple 16, published" in text and "22.26 s" in text and "2.53×" in text
    assert (tmp_path / "cnc.png").read_bytes()[:4] == b"\x89PNG"
    html = tmp_path / "r.html"
    complexity.write_report(out, html)
    assert "data:image/png;base64," in html.read_text()


@pytest.mark.parametrize("argv, words", [
    (["compare", "nowhere"], "unknown machine"),
    (["compare", "gkm", "--report", "x.pdf"], ".md or .html"),
    (["compare", "gkm", "--engine", "maple"], "invalid choice"),
])
def test_compare_bad_input(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_engine_not_installed(monkeypatch, capsys):
    import importlib
    real = importlib.import_module

    def fake(name, *a, **k):
        if name == "symengine":
            raise ImportError("no symengine")
        return real(name, *a, **k)
    monkeypatch.setattr(importlib, "import_module", fake)
    assert main(["compare", "gkm", "--engine", "symengine"]) == 2
    assert "not installed" in capsys.readouterr().err
