"""`import aerohook` and `aerohook --help` load nothing heavy: no numpy, no
pymavlink, no C core, no simulator (they are imported by the command that runs)."""
from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ["numpy", "pymavlink", "scipy", "matplotlib", "cv2", "cffi", "aerohook.core._core", "aerohook.sim.sitl"]


def loaded_after(code: str) -> set[str]:
    probe = f"import sys\n{code}\nimport json; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_import_aerohook_is_cheap():
    mods = loaded_after("import aerohook")
    assert not [m for m in HEAVY if m in mods]


def test_parsing_the_command_line_imports_no_command_body():
    mods = loaded_after("from aerohook import cli\ncli.build_parser().format_help()")
    heavy = [m for m in HEAVY if m in mods]
    assert not heavy, heavy


def test_attribute_access_still_finds_the_sub_modules():
    import aerohook

    assert aerohook.params.default()["tunable"]
    assert hasattr(aerohook.rotation, "mul")


def test_the_scenario_names_the_parser_offers_are_the_simulators():
    from aerohook.sim import scenarios
    from aerohook.commands.scenario_cmd import SCENARIO_NAMES

    assert list(SCENARIO_NAMES) == list(scenarios.SCENARIOS)


def test_top_level_help_imports_no_command_module_and_lists_the_same_commands():
    """`aerohook --help` reads the command list from the modules' sources; it must say
    exactly what the parser with every command registered says."""
    probe = ("import sys, io, contextlib\nfrom aerohook import cli\nbuf = io.StringIO()\n"
             "with contextlib.redirect_stdout(buf):\n    try:\n        cli.main(['--help'])\n"
             "    except SystemExit:\n        pass\n"
             "lean = buf.getvalue()\nloaded = sorted(m for m in sys.modules if m.endswith('_cmd'))\n"
             "import json; print(json.dumps([lean, loaded, cli.build_parser().format_help()]))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    lean, loaded, full = json.loads(out.stdout.splitlines()[-1])
    assert loaded == []
    assert lean == full


def test_a_command_imports_only_its_own_module():
    mods = loaded_after("from aerohook import cli\ncli.build_parser(['params', '--help'])")
    assert sorted(m for m in mods if m.endswith("_cmd")) == ["aerohook.commands.params_cmd"]
