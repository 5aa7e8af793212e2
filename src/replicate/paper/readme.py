"""Splice generated results into README.md between marker comments.

``python -m replicate readme`` (:func:`replicate.commands.outputs.readme`) copies
``results/comparison_headline.md`` between ``<!-- headline:start -->`` and
``<!-- headline:end -->`` and, when present,
``benchmarks/results.md`` between the ``benchmarks`` markers, so the README shows generated
numbers, never hand-typed ones.

Examples
--------
>>> splice("a\\n<!-- x:start -->\\nold\\n<!-- x:end -->\\nb\\n", "x", "new")
'a\\n<!-- x:start -->\\nnew\\n<!-- x:end -->\\nb\\n'
"""

from __future__ import annotations

import re


def splice(text: str, marker: str, body: str) -> str:
    """Replace what stands between the ``marker`` comments with ``body``."""
    pattern = re.compile(
        rf"(<!-- {marker}:start -->\n).*?(\n<!-- {marker}:end -->)", flags=re.DOTALL
    )
    if not pattern.search(text):
        raise ValueError(f"README: markers '<!-- {marker}:start/end -->' not found")
    return pattern.sub(lambda m: m.group(1) + body.strip("\n") + m.group(2), text, count=1)
