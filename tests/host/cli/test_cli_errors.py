"""The command line's one error boundary, tried with the inputs a careless user gives
`aerohook params --file`: each is a one-line message on stderr and exit status 2,
nothing on stdout; a traceback only with --debug. A good file still prints strict JSON."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from importlib import resources

import pytest

from aerohook import cli

DEFAULT = resources.files("aerohook").joinpath("data", "params.toml").read_text()


def variant(tmp_path, old: str, new: str, name: str = "p.toml"):
    assert old in DEFAULT, old
    p = tmp_path / name
    p.write_text(DEFAULT.replace(old, new, 1))
    return p


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_user_error(code, out, err, *words):
    assert code == 2 and out == "", (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], lines[0]


@pytest.mark.parametrize("old,new,words", [
    ("mass = 1.442", "mass = inf", ("bodies[0].mass", "finite")),
    ("mass = 1.442", "mass = 1e300", ("bodies[0].mass = 1e+300 kg outside (0, 100]",)),
    ("mass = 1.442", "mass = -1.0", ("bodies[0].mass = -1 kg outside",)),
    ("mass = 1.442", 'mass = "heavy"', ("bodies[0].mass", "must be a number")),
    ("k_t = 1.0738e-5", "k_t = inf", ("rotors", "k_t", "finite")),
    ("gravity = 9.80665", "gravity = nan", ("gravity must be finite",)),
    ("k_tau = 1.579e-7", "k_tua = 1.579e-7", ("unknown key 'rotors.k_tua'", "did you mean 'k_tau'")),
    ("gravity = 9.80665", "gravty = 9.80665", ("unknown key 'gravty'", "did you mean 'gravity'")),
    ("[servo]", "[sevro]", ("unknown key 'sevro'", "did you mean 'servo'")),
    ("gravity = 9.80665", "gravity = 9.80665 = 3", ("not valid TOML",)),
])
def test_a_bad_value_or_key_is_one_line_and_exit_2(tmp_path, capsys, old, new, words):
    p = variant(tmp_path, old, new)
    assert_one_line_user_error(*run(capsys, "params", "--file", str(p)), str(p), *words)


def test_bad_files_and_paths(tmp_path, capsys):
    empty = tmp_path / "empty.toml"
    empty.write_text("  \n")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(bytes(range(256)) * 4)
    half = tmp_path / "half.toml"
    half.write_text(DEFAULT.split("[rotors]")[0])
    cases = [(tmp_path / "missing.toml", "no such file"), (tmp_path, "is a directory"), (empty, "is empty"),
             (binary, "not a text file"), (empty / "x.toml", "no such file"), (half, "missing key 'rotors'")]
    for path, words in cases:
        assert_one_line_user_error(*run(capsys, "params", "--file", str(path)), words)


def test_the_default_and_a_good_copy_print_strict_json(tmp_path, capsys):
    p = variant(tmp_path, "mass = 0.021", "mass = 0.05")
    code, out, _ = run(capsys, "params", "--file", str(p))
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert code == 0 and d["bodies"][2]["mass"] == 0.05
    # eq 3.24: hover throttle sqrt(m g / (4 k_t)) / k_r, from the file's own numbers
    m = 1.442 + 0.119 + 0.05
    assert d["derived"]["hover_throttle_percent"] == pytest.approx(math.sqrt(m * 9.80665 / (4 * 1.0738e-5)) / 11.783)


def test_debug_shows_the_traceback(tmp_path):
    p = variant(tmp_path, "gravity = 9.80665", "gravity = nan")
    exe = [sys.executable, "-c", "import sys; from aerohook.cli import main; sys.exit(main(sys.argv[1:]))"]
    plain = subprocess.run(exe + ["params", "--file", str(p)], capture_output=True, text=True, timeout=60)
    debug = subprocess.run(exe + ["--debug", "params", "--file", str(p)], capture_output=True, text=True, timeout=60)
    assert plain.returncode == 2 and "Traceback" not in plain.stderr
    assert debug.returncode != 0 and "Traceback" in debug.stderr and re.search(r"ParamsError: .*gravity", debug.stderr)


def test_a_bug_is_one_line_exit_1(capsys, monkeypatch):
    from aerohook.commands import params_cmd

    def boom(args):
        raise ZeroDivisionError("division by zero")
    monkeypatch.setattr(params_cmd, "run", boom)
    code = cli.main(["params"])  # the parser binds func at build time: rebuild picks up the patch
    _, err = capsys.readouterr()
    assert code == 1 and "internal error: ZeroDivisionError" in err and "--debug" in err
