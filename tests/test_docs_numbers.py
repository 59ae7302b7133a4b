"""One source per number: the measured blocks of README and docs/ are the CSVs of benchmarks/results/.

benchmarks/doc_numbers.py renders every `<!-- numbers: NAME -->` block from the newest CSV rows; a
block edited by hand, or a CSV re-measured without re-rendering the pages, fails here. README's
"What to expect" must quote only numbers that the docs' blocks give with the same value.
"""

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("doc_numbers", ROOT / "benchmarks" / "doc_numbers.py")
dn = importlib.util.module_from_spec(spec)
spec.loader.exec_module(dn)

NUMBER = re.compile(r"\d(?:\d|,(?=\d{3}))*(?:\.\d+)?(?:e[−-]?\d+)?")  # 1,600 is one number; "400, 1,600" two


@pytest.mark.parametrize("name", dn.FILES)
def test_every_numbers_block_is_what_its_csv_gives(name):
    text = (ROOT / name).read_text()
    assert dn.BLOCK.search(text), f"{name}: no numbers block"
    assert text == dn.render(text), (f"{name}: a numbers block differs from benchmarks/results/ "
                                     "(run `python benchmarks/doc_numbers.py --write`)")


def test_readme_quotes_only_numbers_the_docs_give_with_the_same_value():
    expect = dn.blocks((ROOT / "README.md").read_text())["expect"]
    docs = "".join(b for name in dn.FILES[1:] for b in dn.blocks((ROOT / name).read_text()).values())
    # prose numbers of the README that name a setting or a size, not a measurement
    settings = {"1", "400", "0.04", "4", "5", "1.5e-5"}
    quoted = set(NUMBER.findall(docs))
    missing = [n for n in NUMBER.findall(expect) if n not in quoted and n not in settings]
    assert not missing, f"README quotes numbers that no docs/ block gives: {missing}"


def test_a_block_with_an_unknown_name_is_an_error_not_left_alone():
    with pytest.raises(KeyError, match="unknown numbers block 'nonsense'"):
        dn.render("<!-- numbers: nonsense -->\nold\n<!-- /numbers -->")


def test_a_remeasured_row_replaces_the_rows_it_repeats():
    rows = [{"date": "2026-12-15", "machine": "A", "case": "x", "v": 1.0},
            {"date": "2026-12-19", "machine": "B", "case": "x", "v": 2.0},
            {"date": "2026-12-15", "machine": "A", "case": "y", "v": 3.0}]
    assert [r["v"] for r in dn.newest(rows, "case")] == [2.0, 3.0]
