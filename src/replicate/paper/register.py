"""The assumptions register (``docs/assumptions.md``) as seen by the report.

The report links every explanation to its register entry: :func:`register_entries` finds
each ``### A-<TOPIC>-n: title`` heading and its GitHub anchor, and
:func:`check_assumption_ids` tells which cited ids are missing from the register.

Examples
--------
>>> register_entries(["### A-GT-1: the gamma of game theory\\n"])
{'A-GT-1': 'a-gt-1-the-gamma-of-game-theory'}
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

__all__ = ["github_anchor", "register_entries", "check_assumption_ids", "register_texts"]

_HEADING = re.compile(r"^#{2,4}\s+(A-[A-Z][A-Z0-9]*-\d+)\b[^\n]*$", re.M)


def github_anchor(heading: str) -> str:
    """GitHub's anchor for a Markdown heading text.

    >>> github_anchor("A-CMP-1: Energy of Table IV (left Riemann sum)")
    'a-cmp-1-energy-of-table-iv-left-riemann-sum'
    """
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def register_entries(texts: Iterable[str]) -> dict[str, str]:
    """``{assumption id: anchor}`` of every ``### A-<TOPIC>-n: title`` heading in ``texts``."""
    out = {}
    for text in texts:
        for m in _HEADING.finditer(text):
            heading = m.group(0).lstrip("#").strip()
            out.setdefault(m.group(1), github_anchor(heading))
    return out


def check_assumption_ids(cited: Iterable[str], defined: Iterable[str],
                         merged_register: bool) -> tuple[list[str], list[str]]:
    """Split cited ids into ``(missing, pending)``.

    An id is *missing* when it is not defined although its topic is (some ``A-TOPIC-n``
    exists) or the merged register ``docs/assumptions.md`` exists; it is *pending* when
    nobody has written that topic's entries yet (the register is being written). A
    topic wildcard ``A-TOPIC-*`` needs at least one entry of the topic.

    >>> check_assumption_ids(["A-GT-1", "A-GT-2", "A-LPV-1"], ["A-GT-1"], False)
    (['A-GT-2'], ['A-LPV-1'])
    >>> check_assumption_ids(["A-LPV-1"], ["A-GT-1"], True)
    (['A-LPV-1'], [])
    """
    defined = set(defined)
    topics = {d.rsplit("-", 1)[0] for d in defined}
    missing, pending = [], []
    for aid in dict.fromkeys(cited):
        topic = aid.rsplit("-", 1)[0]
        ok = (topic in topics) if aid.endswith("-*") else (aid in defined)
        if ok:
            continue
        if merged_register or topic in topics:
            missing.append(aid)
        else:
            pending.append(aid)
    return missing, pending


def register_texts(paths) -> tuple[list[str], bool]:
    texts, merged = [], False
    for p in paths or []:
        p = Path(p)
        if p.is_dir():
            for f in sorted(p.glob("*.md")):
                texts.append(f.read_text(encoding="utf-8"))
        elif p.is_file():
            texts.append(p.read_text(encoding="utf-8"))
            merged = merged or p.name == "assumptions.md"
    return texts, merged
