"""The seeded bugs of `make mutants` stay applicable: each snippet occurs exactly once in its file, as the tree changes."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "mutation"))
from catalogue import MUTANTS


def test_every_mutant_applies_to_the_tree_exactly_once_and_changes_it():
    assert len({m.id for m in MUTANTS}) == len(MUTANTS) >= 20
    for m in MUTANTS:
        text = (ROOT / m.path).read_text()
        assert text.count(m.old) == 1, (m.id, m.path, text.count(m.old))
        assert m.new != m.old, m.id
        assert m.first and all((ROOT / f).is_file() for f in m.first), (m.id, m.first)
