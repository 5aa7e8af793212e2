"""Splice generated results into README.md between marker comments.

``python -m replicate readme`` copies ``results/comparison_headline.md`` between
``<!-- headline:start -->`` and ``<!-- headline:end -->`` and, when present,
``benchmarks/results.md`` between the ``benchmarks`` markers, so the README shows generated
numbers, never hand-typed ones.

Examples
--------
>>> splice("a\\n<!-- x:start -->\\nold\\n<!-- x:end -->\\nb\\n", "x", "new")
'a\\n<!-- x:start -->\\nnew\\n<!-- x:end -->\\nb\\n'
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from replicate import io


def splice(text: str, marker: str, body: str) -> str:
    """Replace what stands between the ``marker`` comments with ``body``."""
    pattern = re.compile(
        rf"(<!-- {marker}:start -->\n).*?(\n<!-- {marker}:end -->)", flags=re.DOTALL
    )
    if not pattern.search(text):
        raise ValueError(f"README: markers '<!-- {marker}:start/end -->' not found")
    return pattern.sub(lambda m: m.group(1) + body.strip("\n") + m.group(2), text, count=1)


def cli(argv: list[str]) -> int:
    """``python -m replicate readme [--readme README.md]``."""
    ap = argparse.ArgumentParser(prog="replicate readme", description=cli.__doc__)
    ap.add_argument("--readme", default="README.md")
    ap.add_argument("--headline", default="results/comparison_headline.md")
    ap.add_argument("--benchmarks", default="benchmarks/results.md")
    args = ap.parse_args(argv)
    readme = Path(args.readme)
    text = readme.read_text()
    headline = Path(args.headline)
    if not headline.is_file():
        raise FileNotFoundError(f"{headline}: run `snakemake --cores 2 compare` first")
    text = splice(text, "headline", headline.read_text())
    bench = Path(args.benchmarks)
    if bench.is_file():  # nest its headings under the README's "## Benchmarks"
        body = re.sub(r"^(#+) ", r"##\1 ", bench.read_text(), flags=re.M)
        text = splice(text, "benchmarks", body)
    with io.atomic_write(readme) as tmp:
        tmp.write_text(text)
    print(f"updated {readme}")
    return 0
