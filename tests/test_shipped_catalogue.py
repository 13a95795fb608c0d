"""The catalogue that ships with reconkin: complete, sound, and not stale.

A random sample of its rows is analysed again on every run (the seed is in the failure
message) and must give the stored record, so the shipped data cannot silently fall
behind the code that made it.
"""

from __future__ import annotations

import json
import random

import pytest

from reconkin import gkm
from reconkin.catalogue import Catalogue, analyse, parse_code, shipped_path
from reconkin.cli import main

SAMPLE = 3
COMPARED = ("family", "status", "generic_rank", "ops_vector", "ops_newton_euler", "ops_frames",
            "cheapest_frame", "classes")


@pytest.fixture(scope="module")
def shipped():
    with Catalogue.open(shipped_path(), readonly=True) as cat:
        yield cat


def test_every_structure_is_there_and_analysed(shipped):
    rows = shipped.query()
    assert len(rows) == gkm.N_CONFIGURATIONS == 3072
    assert {r["status"] for r in rows} == {"ok"}
    assert {r["code"] for r in rows} == {c.code for c in gkm.configurations()}


def test_a_random_sample_analysed_again_gives_the_stored_rows(shipped):
    seed = random.randrange(2 ** 32)
    rng = random.Random(seed)
    codes = rng.sample([c.code for c in gkm.configurations()], SAMPLE)
    for code in codes:
        stored = shipped.get(code)
        fresh = analyse(parse_code(code), shipped.template)
        for key in COMPARED:
            got = fresh[key] if key != "classes" else sorted(fresh[key])
            want = stored[key] if key != "classes" else sorted(stored[key])
            assert got == want, f"{code} {key}: shipped {want!r}, now {got!r} (seed {seed})"
        assert json.loads(json.dumps(fresh["singularity"]))["factors"] == \
            stored["singularity"]["factors"], f"{code}: factors differ (seed {seed})"


def test_query_and_show_read_it_without_db(capsys):
    assert main(["catalogue", "query", "--types", "TTT", "--family", "cnc", "--json",
                 "--limit", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["db"] == str(shipped_path()) and out["count"] == 2
    assert main(["catalogue", "show", "R-90.R0.R90.R-90.R90.R0"]) == 0
    assert "R-90.R0.R90.R-90.R90.R0" in capsys.readouterr().out


def test_query_bounds_the_cheapest_frame_count(shipped, capsys):
    """--ops-method cheapest-frame bounds ops_frames[cheapest_frame]: exactly the rows
    whose cheapest count is at most N, and the table shows it as count@frame."""
    rows = shipped.query()
    want = sorted(r["code"] for r in rows if r["ops_frames"][r["cheapest_frame"]] <= 40)
    got = sorted(r["code"] for r in shipped.query(max_ops=40, ops_method="cheapest-frame"))
    assert got == want and 0 < len(want) < len(rows)
    assert all(min(r["ops_frames"]) == r["ops_frames"][r["cheapest_frame"]] for r in rows)
    capsys.readouterr()
    assert main(["catalogue", "query", "--max-ops", "37", "--ops-method", "cheapest-frame",
                 "--types", "TTTRRR", "--limit", "1"]) == 0
    out = capsys.readouterr().out
    import re
    assert "ops_k@k" in out and re.search(r" (3[0-7]|[12][0-9])@[1-5] ", out), out
