"""A griffe extension for qfree's site: the doctest examples of the docstrings (``>>>`` lines and the output
after them) are shown as Python console code, not read as Markdown (where ``[3.0]`` is a link and ``>`` a
quotation)."""

from __future__ import annotations

import griffe


def fence(text: str) -> str:
    """Each run of doctest lines (a ``>>>`` line, then lines up to a blank one) in a ``pycon`` fence."""
    out: list[str] = []
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith(">>>"):
            indent = line[: len(line) - len(line.lstrip())]
            block = []
            while i < len(lines) and lines[i].strip():
                block.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i].lstrip())
                i += 1
            out += [f"{indent}```pycon", *(f"{indent}{b}" for b in block), f"{indent}```"]
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


class DoctestFences(griffe.Extension):
    def on_instance(self, *, node, obj, agent, **kwargs) -> None:
        if obj.docstring is not None and ">>>" in obj.docstring.value:
            obj.docstring.value = fence(obj.docstring.value)
