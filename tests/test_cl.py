"""Cutter-location input (reconkin.machining.cl): CSV and APT CL data as CAM systems
write them, and files from strangers: every malformed file is exactly one line naming
the file, the line and the field; nothing is ever evaluated; CSV round trips exactly."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from reconkin import MachineError
from reconkin.machining import CLData, parse_cl, read_cl, write_cl_csv
from reconkin.machining.cl import MAX_LINE_BYTES, data as cl_data
from reconkin.machining.cl.text import read_lines
from reconkin.support import memory

DATA = Path(__file__).parent / "data"


def error(text: str, name: str = "part.apt", **kwargs) -> str:
    """The message of reading ``text`` as the file ``name``; asserts it is one line."""
    with pytest.raises(MachineError) as info:
        parse_cl(text, name, **kwargs)
    message = str(info.value)
    assert "\n" not in message and "Traceback" not in message
    return message


def write(folder: Path, name: str, content: str | bytes) -> Path:
    path = folder / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


# --- a realistic APT file --------------------------------------------------------------


def test_hemisphere_program_as_a_cam_system_writes_it():
    cl = read_cl(DATA / "hemisphere.apt")
    assert isinstance(cl, CLData) and len(cl) == 15
    assert cl.part == "HEMISPHERE R40 / OP20 NORMAL FINISH" and cl.units == "mm"
    assert cl.line.tolist() == [15, 17, 19, 21, 22, 23, 24, 26, 30, 31, 32, 33, 34, 35, 37]
    assert cl.rapid.tolist() == [True, True] + [False] * 12 + [True]
    np.testing.assert_array_equal(cl.feed[2:14], [250.0] + [1200.0] * 11)
    assert np.isnan(cl.feed[[0, 1, 14]]).all()
    (tool,) = cl.tools
    assert (tool.line, tool.start, tool.number, tool.diameter, tool.corner_radius) == (
        9, 0, 1, 10.0, 2.0)
    assert [n for n, _ in cl.notes] == [8, 11, 12, 13, 29, 38, 39]
    assert cl.notes[1] == (11, "SPINDL/RPM,12000.000000,CLW")
    # the cutting points lie on the sphere R40, the tool axis along its normal
    # (independently: the tip divided by the radius), to the file's 4-6 decimals
    cut = slice(2, 14)
    np.testing.assert_allclose(np.linalg.norm(cl.points[cut], axis=1), 40.0, atol=1e-4)
    np.testing.assert_allclose(cl.axes[cut], cl.points[cut] / 40.0, atol=2e-6)
    np.testing.assert_allclose(np.linalg.norm(cl.axes, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cl.points[1], cl.points[2] + 12 * cl.axes[2], atol=1e-4)


def test_arrays_are_read_only():
    cl = read_cl(DATA / "hemisphere.apt")
    for a in (cl.points, cl.axes, cl.feed, cl.rapid, cl.line):
        with pytest.raises(ValueError):
            a[0] = 0


# --- APT semantics ---------------------------------------------------------------------


def test_continuation_lines_and_comments():
    cl = parse_cl("$$ header\n\n  goto / 1, 2, $ $$ the rest follows\n\n$$ inside\n"
                  "  3, 0, 0, 2 $$ tilted\nGOTO/4,5,6$$no space\n", "x.apt")
    assert cl.points.tolist() == [[1, 2, 3], [4, 5, 6]]
    assert cl.axes.tolist() == [[0, 0, 1], [0, 0, 1]]          # kept by the 3-value GOTO
    assert cl.line.tolist() == [3, 7]


def test_rapid_is_the_next_motion_only_and_fedrat_in_either_order():
    cl = parse_cl("GOTO/0,0,0\nRAPID\nGOTO/1,0,0\nGOTO/2,0,0\nFEDRAT/MMPM,300\n"
                  "GOTO/3,0,0\nRAPID\nGOTO/4,0,0\nGOTO/5,0,0\nfedrat/ 90 , ipm\n"
                  "GOTO/6,0,0\nFEDRAT/120\nGOTO/7,0,0", "f.apt")
    assert cl.rapid.tolist() == [False, True, False, False, True, False, False, False]
    np.testing.assert_array_equal(cl.feed, [np.nan, np.nan, np.nan, 300, np.nan, 300,
                                            90 * 25.4, 120])


def test_units_inches_convert_lengths_feeds_and_the_cutter():
    cl = parse_cl("UNITS/INCHES\nCUTTER/0.5,0.125\nFEDRAT/10\nGOTO/1,2,3,0,0,5\n"
                  "FEDRAT/508,MMPM\nGOTO/1,1,1", "in.apt")
    assert cl.units == "inch"
    np.testing.assert_allclose(cl.points, [[25.4, 50.8, 76.2], [25.4, 25.4, 25.4]],
                               rtol=1e-15)
    np.testing.assert_allclose(cl.feed, [254.0, 508.0], rtol=1e-15)
    assert (cl.tools[0].diameter, cl.tools[0].corner_radius) == (12.7, 3.175)
    assert cl.axes.tolist() == [[0, 0, 1], [0, 0, 1]]


def test_three_value_goto_keeps_the_axis_and_multax_off_resets_it():
    cl = parse_cl("GOTO/0,0,0\nGOTO/1,0,0,0,3,4\nGOTO/2,0,0\nMULTAX/OFF\nGOTO/3,0,0", "m.apt")
    np.testing.assert_allclose(cl.axes, [[0, 0, 1], [0, 0.6, 0.8], [0, 0.6, 0.8],
                                         [0, 0, 1]], rtol=0, atol=1e-16)


def test_tools_each_with_its_first_point():
    cl = parse_cl("LOADTL/3\nCUTTER/6\nGOTO/0,0,0\nCUTTER/12,1\nLOADTL/7,LENGTH,80\n"
                  "GOTO/1,0,0\nGOTO/2,0,0\nLOADTL/2\nGOTO/3,0,0", "t.apt")

    def known(x):
        return None if isinstance(x, float) and math.isnan(x) else x

    assert [tuple(map(known, (t.line, t.start, t.number, t.diameter, t.corner_radius)))
            for t in cl.tools] == [(1, 0, 3, 6.0, None), (4, 1, 7, 12.0, 1.0),
                                   (8, 3, 2, None, None)]


def test_fini_stops_and_other_statements_are_notes_never_code(tmp_path):
    marker = tmp_path / "ran"
    payload = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    cl = parse_cl(f"INSERT {payload}\nGOTO/0,0,0\n{payload}\nFINI\nGOTO/x,y,z\n", "n.apt")
    assert cl.notes == ((1, f"INSERT {payload}"), (3, payload))
    assert len(cl) == 1 and not marker.exists()


# --- CSV ---------------------------------------------------------------------------


def test_csv_header_in_any_order_and_without_header():
    a = parse_cl("K, J, I, Z, Y, X, Feed\n1,0,0,3,2,1,\n0,2,0,6,5,4,100\n", "a.csv")
    b = parse_cl("1,2,3,0,0,1\n", "b.csv")
    assert a.points.tolist() == [[1, 2, 3], [4, 5, 6]]
    assert a.axes.tolist() == [[0, 0, 1], [0, 1, 0]]
    assert np.isnan(a.feed[0]) and a.feed[1] == 100 and not a.rapid.any()
    assert b.points.tolist() == [[1, 2, 3]] and np.isnan(b.feed).all()
    c = parse_cl('"x","y","z","i","j","k","rapid"\n1,2,3,0,0,1,1\n1,2,3,0,0,1,0\n', "c.csv")
    assert c.rapid.tolist() == [True, False] and np.isnan(c.feed).all()


def test_round_trip_csv_is_exact(tmp_path):
    cl = read_cl(DATA / "hemisphere.apt")
    out = tmp_path / "path.csv"
    write_cl_csv(cl, out)
    back = read_cl(out)
    for name in ("points", "axes", "feed", "rapid"):
        np.testing.assert_array_equal(getattr(back, name), getattr(cl, name))
    assert back.line.tolist() == list(range(2, 17))
    assert os.listdir(tmp_path) == ["path.csv"]


def test_round_trip_of_normalized_axes_is_exact(tmp_path):
    rng = np.random.default_rng(7)
    scale = 10.0 ** rng.integers(-3, 4, (1000, 1))
    rows = np.column_stack([rng.uniform(-500, 500, (1000, 3)),
                            rng.normal(size=(1000, 3)) * scale])
    first = parse_cl("\n".join(",".join(map(repr, r)) for r in rows.tolist()), "r.csv")
    unit = rows[:, 3:] / np.linalg.norm(rows[:, 3:], axis=1, keepdims=True)
    np.testing.assert_allclose(first.axes, unit, rtol=0, atol=4e-16)
    write_cl_csv(first, tmp_path / "again.csv")
    again = read_cl(tmp_path / "again.csv")
    np.testing.assert_array_equal(again.axes, first.axes)
    np.testing.assert_array_equal(again.points, rows[:, :3])


def test_write_refuses_a_folder_and_leaves_it(tmp_path):
    cl = parse_cl("GOTO/0,0,0", "x.apt")
    (tmp_path / "out.csv").mkdir()
    with pytest.raises(MachineError, match="is a directory"):
        write_cl_csv(cl, tmp_path / "out.csv")
    assert os.listdir(tmp_path) == ["out.csv"] and not os.listdir(tmp_path / "out.csv")


# --- text: line ends, byte-order marks, names ------------------------------------------


def test_crlf_cr_and_a_byte_order_mark_read_as_lf(tmp_path):
    text = "UNITS/MM\nGOTO/1,$\n2,3\n\nRAPID\nGOTO/4,5,6,1,0,0\n"
    plain = read_cl(write(tmp_path, "lf.apt", text))
    for name, variant in (("crlf.apt", text.replace("\n", "\r\n")),
                          ("cr.apt", text.replace("\n", "\r"))):
        other = read_cl(write(tmp_path, name, b"\xef\xbb\xbf" + variant.encode()))
        for field in ("points", "axes", "feed", "rapid", "line"):
            np.testing.assert_array_equal(getattr(other, field), getattr(plain, field))
    csv = read_cl(write(tmp_path, "bom.csv", b"\xef\xbb\xbfx,y,z,i,j,k\r\n1,2,3,0,0,1\r\n"))
    assert csv.points.tolist() == [[1, 2, 3]] and csv.line.tolist() == [2]


@pytest.mark.parametrize("chunk", [1, 2, 3, 5, 8, 13])
def test_lines_are_the_same_whatever_the_chunk(chunk):
    import io
    raw = "\ufeffé,1\r\nß\r\rlast ü".encode()
    lines = list(read_lines(io.BytesIO(raw), "x", chunk=chunk))
    assert lines == [(1, "é,1"), (2, "ß"), (3, ""), (4, "last ü")]


def test_file_names_with_quotes_and_newlines_stay_one_line(tmp_path):
    path = write(tmp_path, "a \"b\" 'c'\nd.apt", "GOTO/1,2\n")
    with pytest.raises(MachineError) as info:
        read_cl(path)
    message = str(info.value)
    assert "\n" not in message
    assert message == f"{path}:1: GOTO: expected 3 values (x,y,z) or 6 (x,y,z,i,j,k), " \
        f"got 2 values".replace("\n", "\\n")


def test_not_a_regular_file(tmp_path):
    fifo = tmp_path / "path.apt"
    os.mkfifo(fifo)
    with pytest.raises(MachineError, match=r"path.apt: cannot read: a FIFO, not a CL file"):
        read_cl(fifo)                                # and does not block
    with pytest.raises(MachineError, match="cannot read: a directory"):
        read_cl(tmp_path)
    with pytest.raises(MachineError, match=r"missing.csv: cannot read: No such file"):
        read_cl(tmp_path / "missing.csv")
    with pytest.raises(MachineError, match=r"cannot read: a file name cannot hold a NUL"):
        read_cl("path\0.apt")


# --- the format ----------------------------------------------------------------------


@pytest.mark.parametrize("name, text", [
    ("p.CLS", "GOTO/1,2,3"), ("p.aptsource", "GOTO/1,2,3"), ("p.cl", "GOTO/1,2,3"),
    ("p.txt", "$$ CAM\nGOTO/1,2,3"), ("p", "\n\nPARTNO X\nGOTO/1,2,3"),
    ("p", "1,2,3,0,0,1"), ("p.txt", "x,y,z,i,j,k\n1,2,3,0,0,1"),
])
def test_format_from_the_extension_or_the_content(name, text):
    assert parse_cl(text, name).points.tolist() == [[1, 2, 3]]


def test_format_given_overrides_the_extension():
    assert parse_cl("GOTO/1,2,3", "p.csv", format="apt").points.tolist() == [[1, 2, 3]]
    assert error("GOTO/1,2,3", "p.apt", format="csv") == (
        "p.apt:1: field 1 of the header is not a column name: 'goto/1' (expected "
        "x,y,z,i,j,k[,feed][,rapid], separated by commas)")
    assert error("GOTO/1,2,3", format="xml") == "format must be one of csv, apt, got 'xml'"


# --- malformed files: exactly one line --------------------------------------------------

FILLER = "$$ line\n" * 16


@pytest.mark.parametrize("text, message", [
    (FILLER + "GOTO/1,2,3,0,abc,1", "part.apt:17: GOTO: field 5 (j) is not a number: 'abc'"),
    ("GOTO/1,2,3,0,1", "part.apt:1: GOTO: expected 3 values (x,y,z) or 6 (x,y,z,i,j,k), "
                       "got 5 values"),
    ("GOTO/1,2,3,", "part.apt:1: GOTO: field 4 (i) is empty"),
    ("GOTO/1,,3", "part.apt:1: GOTO: field 2 (y) is empty"),
    ("GOTO/1,2,3\nGOTO/1,2,3,0,0,0", "part.apt:2: GOTO: fields 4-6 (i,j,k): the tool "
                                     "axis is zero"),
    ("GOTO/1,2,3,0,0,nan", "part.apt:1: GOTO: field 6 (k) is not a number: 'nan'"),
    ("GOTO/1,2,inf", "part.apt:1: GOTO: field 3 (z) is not a number: 'inf'"),
    ("GOTO/1,2,1_0", "part.apt:1: GOTO: field 3 (z) is not a number: '1_0'"),
    ("GOTO/1,2,\u0663", "part.apt:1: GOTO: field 3 (z) is not a number: '\u0663'"),
    ("GOTO/1e999,2,3", "part.apt:1: GOTO: field 1 (x) is not a finite number: inf"),
    ("GOTO 1,2,3", "part.apt:1: GOTO: expected GOTO/ and its values"),
    ("GOTO/1,2,$\n$$ only a comment", "part.apt:1: the statement continues ($) past the "
                                      "end of the file"),
    ("FEDRAT/0\nGOTO/1,2,3", "part.apt:1: FEDRAT: field 1 (feed) must be a number > 0, "
                             "got 0.0"),
    ("FEDRAT/fast", "part.apt:1: FEDRAT: field 1 (feed) is not a number: 'fast'"),
    ("FEDRAT/0.1,IPR", "part.apt:1: FEDRAT: field 2 (unit) must be MMPM or IPM (a feed per "
                       "minute), got 'IPR'"),
    ("FEDRAT/100,MMPM,2", "part.apt:1: FEDRAT: expected the feed and optionally MMPM or "
                          "IPM, got 3 values"),
    ("UNITS/FEET", "part.apt:1: UNITS: expected MM or INCHES, got 'FEET'"),
    ("GOTO/1,2,3\nUNITS/INCHES", "part.apt:2: UNITS: the units change after the first "
                                 "GOTO: give UNITS before any motion"),
    ("LOADTL/T1", "part.apt:1: LOADTL: field 1 (tool number) is not a whole number: 'T1'"),
    ("CUTTER/-10", "part.apt:1: CUTTER: the diameter and corner radius must be finite "
                   "and >= 0"),
    ("MULTAX/MAYBE", "part.apt:1: MULTAX: expected MULTAX, MULTAX/ON or MULTAX/OFF"),
    ("", "part.apt: no points (expected GOTO statements)"),
    ("$$ nothing\n\nPARTNO EMPTY\nFINI\nGOTO/1,2,3", "part.apt: no points (expected GOTO "
                                                     "statements)"),
])
def test_malformed_apt_is_one_line(text, message):
    assert error(text) == message


@pytest.mark.parametrize("text, message", [
    ("x,y,z,i,j,k\n1,2,3,0,0\n", "part.csv:2: expected 6 values (x,y,z,i,j,k), separated "
                                 "by commas; got 5"),
    ("1,2,3,0,0,1\n\n1,2,3,0,0,1,5,6\n", "part.csv:3: expected 6 values (x,y,z,i,j,k), "
                                         "separated by commas; got 8"),
    ("1;2;3;0;0;1\n", "part.csv:1: field 1 of the header is not a column name: "
                      "'1;2;3;0;0;1' (expected x,y,z,i,j,k[,feed][,rapid], separated by "
                      "commas)"),
    ("1\t2\t3\t0\t0\t1\n", "part.csv:1: field 1 of the header is not a column name: "
                           "'1\\t2\\t3\\t0\\t0\\t1' (expected x,y,z,i,j,k[,feed][,rapid], "
                           "separated by commas)"),
    ("1,2,3,4,5\n", "part.csv:1: expected 6 values x,y,z,i,j,k or 7 with the feed, "
                    "separated by commas; got 5"),
    ("x,y,z,i,j,k,x\n", "part.csv:1: field 7 of the header is a second 'x' (expected "
                        "x,y,z,i,j,k[,feed][,rapid], separated by commas)"),
    ("x,y,z,i,j,feed\n", "part.csv:1: the header has no column k"),
    ("x,y,z,i,j,k\n1,2,3,0,abc,1\n", "part.csv:2: field 5 (j) is not a number: 'abc'"),
    ("x,y,z,i,j,k,feed\n1,2,3,0,0,1,nan\n", "part.csv:2: field 7 (feed) is not a number: "
                                            "'nan'"),
    ("x,y,z,i,j,k,feed\n1,2,3,0,0,1,1e400\n", "part.csv:2: field 7 (feed) is not a finite "
                                              "number: inf"),
    ("x,y,z,i,j,k\n1,2,3,0,0,0\n", "part.csv:2: fields 4-6 (i,j,k): the tool axis is zero"),
    ("x,y,z,i,j,k,feed,rapid\n1,2,3,0,0,1,5,1\n", "part.csv:2: field 7 (feed): a rapid "
                                                  "point has no feed (leave the field empty)"),
    ("x,y,z,i,j,k,rapid\n1,2,3,0,0,1,2\n", "part.csv:2: field 7 (rapid) must be 0 or 1, "
                                           "got 2.0"),
    ("x,y,z,i,j,k\n", "part.csv: no points (expected rows x,y,z,i,j,k)"),
    ("\n\n", "part.csv: no points (expected rows x,y,z,i,j,k)"),
])
def test_malformed_csv_is_one_line(text, message):
    assert error(text, "part.csv") == message


@given(st.text(alphabet="GOTFEDRAPIUNSMLX/$,.-+e0123456789 \n\r\t\x00\u00e9\ufeff",
               max_size=120), st.sampled_from(["a.apt", "a.csv", "a"]))
def test_any_text_is_cl_data_or_one_line(text, name):
    try:
        cl = parse_cl(text, name)
    except MachineError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(name), str(exc)
        return
    assert cl.points.shape == cl.axes.shape == (len(cl), 3) and len(cl.line) == len(cl)
    np.testing.assert_allclose(np.linalg.norm(cl.axes, axis=1), 1.0, rtol=0, atol=1e-15)
    assert np.isfinite(cl.points).all()
    assert ((cl.feed > 0) | np.isnan(cl.feed)).all() and np.isnan(cl.feed[cl.rapid]).all()


def test_not_utf8_and_overlong_lines_name_the_line(tmp_path):
    bad = write(tmp_path, "bad.apt", b"GOTO/1,2,3\nPPRINT caf\xe9\n")
    with pytest.raises(MachineError) as info:
        read_cl(bad)
    assert str(info.value) == f"{bad}:2: not UTF-8 text (byte 0xe9 at column 11)"
    long = write(tmp_path, "long.csv", b"1,2,3,0,0,1\n" + b"1" * (MAX_LINE_BYTES + 1))
    with pytest.raises(MachineError) as info:
        read_cl(long)
    assert str(info.value) == f"{long}:2: a line of more than {MAX_LINE_BYTES:,} bytes"
    assert error("GOTO/1,$\n" * (MAX_LINE_BYTES // 7)) == (
        f"part.apt:1: a statement of more than {MAX_LINE_BYTES:,} characters")


def test_memory_is_checked_as_the_points_grow(monkeypatch):
    monkeypatch.setattr(cl_data, "CHECK_EVERY", 4)
    monkeypatch.setattr(memory, "MEMORY_CHECK_BYTES", 0)
    monkeypatch.setattr(memory, "available", lambda: (500, "a test limit"))
    parse_cl("GOTO/1,2,3\n" * 3, "ok.apt")                     # no check yet
    message = error("GOTO/1,2,3\n" * 10, "big.apt")
    assert message.startswith("big.apt: 4 cutter-location points and 0 notes so far needs "
                              "about ")
    assert message.endswith("is available (a test limit): split the file")


def test_bench_runs():
    """bench/cl.py runs (a few points: not a timing test), so that it cannot rot."""
    import json
    import subprocess
    import sys
    bench = Path(__file__).resolve().parents[1] / "bench" / "cl.py"
    run = subprocess.run([sys.executable, str(bench), "--points", "300", "--repeat", "1",
                          "--json"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout)
    assert {kind: r["points"] for kind, r in report.items()} == {"csv": 300, "apt": 300}
