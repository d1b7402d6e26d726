"""MkDocs hooks of qfree's site: the command-line reference is generated from the parser itself, and the
Sphinx roles of the docstrings (``:class:`X```) are rendered as code, so neither can drift from the code."""

from __future__ import annotations

import argparse
import os
import re

MARKER = "<!-- qfree --help of every command -->"
ROLE = re.compile(r":(?:mod|class|func|meth|data|attr|exc|obj):<code>~?([\w.]+)</code>")


def _help_pages() -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: fixed, the same page anywhere
    from sim.cli import build_parser

    parser = build_parser()
    parts = [f"## `qfree`\n\n```text\n{parser.format_help()}```\n"]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                parts.append(f"## `qfree {name}`\n\n```text\n{sub.format_help()}```\n")
                for inner in sub._actions:
                    if isinstance(inner, argparse._SubParsersAction):
                        for name2, sub2 in inner.choices.items():
                            parts.append(f"### `qfree {name} {name2}`\n\n```text\n{sub2.format_help()}```\n")
    return "\n".join(parts)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if MARKER in markdown:
        markdown = markdown.replace(MARKER, _help_pages())
    return markdown


def on_page_content(html: str, page, config, files) -> str:
    return ROLE.sub(lambda m: f"<code>{m.group(1).rsplit('.', 1)[-1]}</code>", html)
