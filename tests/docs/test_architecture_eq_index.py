"""docs/architecture.md's "thesis equation -> file" table is what the code cites
(tools/eq_index.py), so it cannot go stale; and the citation parser reads the forms
the code uses."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "eq_index.py"


def _tool():
    spec = importlib.util.spec_from_file_location("eq_index", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_doc_table_matches_the_code():
    res = subprocess.run([sys.executable, str(TOOL), "--check"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_citation_forms():
    eq = _tool()
    found = [m.group(1) for m in eq.CITE.finditer(
        "/* eq 3.79 */ # eqs 3.23-3.26, 4.4 and 4.5; (eq. 5.10c corrected) equation 7.1; frequency 3.5 Hz")]
    assert found == ["3.79", "3.23-3.26, 4.4 and 4.5", "5.10c", "7.1"]
    assert eq.expand("3.23-3.26, 4.4 and 4.5") == ["3.23", "3.24", "3.25", "3.26", "4.4", "4.5"]
    assert eq.expand("5.10c") == ["5.10"]
    # a range across chapters is two citations, not a sweep
    assert eq.expand("3.79-4.1") == ["3.79", "4.1"]


def test_index_finds_a_citation_in_a_new_file(tmp_path, monkeypatch):
    eq = _tool()
    (tmp_path / "shared_c" / "src" / "flight").mkdir(parents=True)
    (tmp_path / "shared_c" / "src" / "flight" / "ah_new.c").write_text("/* eq 9.99 */\nint x;\n")
    for d in ("firmware", "host/aerohook", "tools"):
        (tmp_path / d).mkdir(parents=True)
    idx = eq.index(tmp_path)
    assert idx == {"9.99": {"shared_c/src/flight/ah_new.c"}}
    # the doc's block is replaced, the rest kept; a doc without the block is refused
    doc = f"# A\n\ntext\n{eq.BEGIN}\nold\n{eq.END}\ntail\n"
    new = eq.replace_block(doc, eq.table(idx))
    assert new.startswith("# A\n\ntext\n") and new.endswith(f"{eq.END}\ntail\n")
    assert "| eq 9.99 | `shared_c/src/flight/ah_new.c` |" in new and "old" not in new
    try:
        eq.replace_block("# no block\n", "x")
    except ValueError:
        pass
    else:
        raise AssertionError("a doc without the generated block must be refused")
