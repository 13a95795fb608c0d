"""Fuzz: mutated machine files through the commands, a fixed number of seeded mutants.

Each mutant of a built-in machine file (bytes flipped, lines dropped or repeated,
values replaced by hostile tokens) is run through ``fk``, ``jacobian`` and ``codegen``.
Every run must end in exit status 0, or 2 with exactly one line on stderr; never a
traceback, never another status, never a file written beside the input.
"""

from __future__ import annotations

import os
import random
import re

import pytest

import reconkin
from reconkin.cli import main

#: Mutants per built-in (seeded: the same ones every run); more for a longer search.
CASES = int(os.environ.get("RECONKIN_FUZZ_CASES", "200"))

TOKENS = ["1e308", "-1e308", "1e20", "nan", "inf", "-inf", "0", "-0.0", "'R'", "'T'",
          "'X'", '"\\u0000"', '"""\nimport os\n"""', "[1, 2]", "{a = 1}", "true",
          "9" * 400, "1e-320", "'deg'", "'rad'", "''", "-90", "180", "1_000", "0x10",
          "[[[[[[[[[[1]]]]]]]]]]", '"*/ #include <stdio.h> /*"']


def _mutate(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    choice = rng.randrange(6)
    if choice == 0 and text:                                  # flip bytes
        data = bytearray(text.encode("utf-8", errors="surrogateescape"))
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return data.decode("utf-8", errors="surrogateescape")
    if choice == 1 and lines:                                 # drop a line
        del lines[rng.randrange(len(lines))]
    elif choice == 2 and lines:                               # repeat a line
        k = rng.randrange(len(lines))
        lines.insert(k, lines[k])
    elif choice == 3:                                         # replace a value
        values = [k for k, line in enumerate(lines) if "=" in line]
        if values:
            k = rng.choice(values)
            key = lines[k].split("=", 1)[0]
            lines[k] = f"{key}= {rng.choice(TOKENS)}"
    elif choice == 4:                                         # repeat the joint tables
        joints = text[text.find("[[joints]]"):]
        return text + ("\n" + joints) * rng.randint(1, 60)
    else:                                                     # truncate
        return text[:rng.randrange(len(text) + 1)]
    return "\n".join(lines) + "\n"


def _argv(kind: int, path: str, n: int) -> list[str]:
    q = ",".join(["0.1"] * n)
    return [["fk", path, "--q", q], ["jacobian", path, "--q", q, "--json"],
            ["jacobian", path, "--q", q, "--method", "newton-euler"],
            ["codegen", path, "--lang", "python"]][kind]


@pytest.mark.parametrize("builtin", ["pa10-6c", "cnc-fig1b"])
def test_mutated_machine_files(tmp_path, capsys, builtin):
    original = reconkin.io.builtin_path(builtin).read_text()
    rng = random.Random(f"fuzz-{builtin}")
    statuses = []
    for _ in range(CASES):
        text = _mutate(original, rng)
        for _ in range(rng.randrange(3)):
            text = _mutate(text, rng)
        path = tmp_path / "m.toml"
        path.write_bytes(text.encode("utf-8", errors="surrogateescape"))
        n = len(re.findall(r"^\s*\[\[\s*joints\s*\]\]", text, flags=re.M)) or 6
        # codegen is symbolic, exponential in the joints: only on tables of a usual size
        argv = _argv(rng.randrange(4 if n <= 8 else 3), str(path), n)
        try:
            status = main(argv)
        except SystemExit as exc:                  # argparse
            status = exc.code
        out = capsys.readouterr()
        assert status in (0, 2), (argv, text, out.err)
        if status == 2:
            lines = out.err.strip().splitlines()
            assert len(lines) == 1 and "Traceback" not in out.err, (text, out.err)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml"]
        statuses.append(status)
    assert 0 in statuses and 2 in statuses, statuses       # answers and refusals both
