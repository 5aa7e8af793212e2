"""Tests of replicate.paper.register: the assumptions register as seen by the report."""

from __future__ import annotations

from replicate.paper.claims import load_claims
from replicate.paper.reference import load_reference, split_ids
from replicate.paper.register import (
    check_assumption_ids,
    github_anchor,
    register_entries,
    register_texts,
)
from tests.conftest import ROOT

REF = ROOT / "data" / "reference"


def test_cited_assumption_ids_exist_in_the_register():
    """Every id cited by explanations.csv / claims.csv is defined once its topic exists.

    Tolerant while the register is being written: an id whose topic has no entry yet is
    *pending*; it becomes an error as soon as the topic has entries or the merged
    docs/assumptions.md exists.
    """
    paths = [ROOT / "docs" / "assumptions.md", ROOT / "docs" / "assumptions.d"]
    texts, merged = register_texts(paths)
    assert merged == (ROOT / "docs" / "assumptions.md").is_file()
    defined = register_entries(texts)
    cited = []
    for _, r in load_reference("explanations.csv", REF).iterrows():
        cited += split_ids(r["assumption_ids"])
    for _, r in load_claims(REF).iterrows():
        cited += split_ids(r["assumptions"])
    assert cited, "the reference tables cite no assumption at all"
    missing, pending = check_assumption_ids(cited, defined, merged)
    assert not missing, f"cited but not defined in docs/assumptions*: {missing}"
    # the comparison's own entries must always be there
    assert not [a for a in pending if a.startswith("A-CMP-")]


def test_check_assumption_ids_semantics():
    defined = register_entries(["### A-GT-1: x\n", "## A-CMP-2 - y\n"])
    assert set(defined) == {"A-GT-1", "A-CMP-2"}
    assert check_assumption_ids(["A-GT-*", "A-CMP-2"], defined, False) == ([], [])
    assert check_assumption_ids(["A-MJ-*"], defined, True) == (["A-MJ-*"], [])
    # a topic without entries is pending until the merged register exists
    assert check_assumption_ids(["A-MJ-1", "A-MJ-*"], defined, False) == ([], ["A-MJ-1",
                                                                                "A-MJ-*"])
    # an undefined number of a known topic is missing even before the merge; duplicates once
    assert check_assumption_ids(["A-GT-2", "A-GT-2"], defined, False) == (["A-GT-2"], [])


def test_register_entries_and_anchors():
    text = ("# Register\n\n### A-CMP-1: Energy of Table IV (left Riemann sum)\nbody\n"
            "#### A-EXP-12: the time base, t0 = 2.0 s\n"
            "##### A-GT-9: too deep\n"
            "### not an entry A-GT-3\n"
            "### A-CMP-1: a second heading of the same id\n")
    entries = register_entries([text])
    assert entries == {"A-CMP-1": "a-cmp-1-energy-of-table-iv-left-riemann-sum",
                       "A-EXP-12": "a-exp-12-the-time-base-t0--20-s"}
    assert github_anchor("A-QLPV-6: gain bound (k_max = 20)") == \
        "a-qlpv-6-gain-bound-k_max--20"


def test_register_texts_reads_files_and_folders(tmp_path):
    part = tmp_path / "assumptions.d"
    part.mkdir()
    (part / "b.md").write_text("### A-B-1: b\n", encoding="utf-8")
    (part / "a.md").write_text("### A-A-1: a\n", encoding="utf-8")
    (part / "notes.txt").write_text("### A-C-1: not markdown\n", encoding="utf-8")
    texts, merged = register_texts([part])
    assert texts == ["### A-A-1: a\n", "### A-B-1: b\n"] and merged is False
    merged_file = tmp_path / "assumptions.md"
    merged_file.write_text("### A-M-1: m\n", encoding="utf-8")
    texts, merged = register_texts([merged_file, part, tmp_path / "missing.md"])
    assert texts[0] == "### A-M-1: m\n" and len(texts) == 3 and merged is True
    assert register_texts(None) == ([], False)
