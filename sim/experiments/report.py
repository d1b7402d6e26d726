"""``report.html`` of a sweep: one page that needs no network to view.

It holds the summary tables (the same text as ``summary.md``, as HTML tables), then every episode's video as
a card (scene, agent, outcome and clearance under it; a filter by agent and by outcome, a few lines of inline
script), the charts (the PNG inlined as a ``data:`` URI), the sweep's parameters and every episode's row
linking its video. The videos are played from ``videos/`` beside the page (relative links: a sweep of
thousands of episodes would make a page of gigabytes if they were inlined), so the output folder is what to
copy or serve; the page itself loads nothing else.
Only the first :data:`PRELOADED` videos load their first frame when the page opens; the others load on play.
"""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path
from urllib.parse import quote

from sim.constants import Outcome

PRELOADED = 24
"""Videos whose metadata and first frame load with the page (``preload="metadata"``); the rest wait."""

STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 1.5em auto; max-width: 110em; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.8em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; white-space: nowrap; }
th { background: #f1f3f5; position: sticky; top: 0; }
td.text { text-align: left; }
tr.error td { background: #fff0f0; }
code { background: #f1f3f5; padding: 0 0.2em; }
img.chart { max-width: 100%; border: 1px solid #ddd; }
video { width: 100%; display: block; background: #000; }
.scroll { overflow-x: auto; }
.filters { margin: 0.5em 0; }
.filters label { margin-right: 1em; }
.cards { display: grid; grid-template-columns: repeat(auto-fill, minmax(16em, 1fr)); gap: 0.8em; }
.card { border: 1px solid #ccc; border-radius: 4px; padding: 0.3em; }
.card .caption { font-size: 13px; padding: 0.2em 0.1em; }
.card .outcome-success { color: #1b7a32; }
.card .outcome-other { color: #b02a2a; }
"""

FILTER_JS = """
function filterCards() {
  const agent = document.getElementById('filter-agent').value;
  const outcome = document.getElementById('filter-outcome').value;
  let shown = 0;
  const cards = document.querySelectorAll('#videos .card');
  for (const card of cards) {
    const keep = (!agent || card.dataset.agent === agent) && (!outcome || card.dataset.outcome === outcome);
    card.hidden = !keep;
    if (keep) shown += 1;
  }
  document.getElementById('shown').textContent = shown + ' of ' + cards.length;
}
"""
"""Shows only the cards of the agent and outcome chosen (no library, nothing fetched)."""

_CELL = re.compile(r"(?<!\\)\|")


def _inline(text: str) -> str:
    """Escaped text, with `code` spans and the markdown escapes of summary.md undone."""
    out = html.escape(text.replace("\\|", "|"), quote=False)
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", out)


def markdown_tables(text: str) -> str:
    """The subset of markdown that ``summary.md`` uses (a ``#`` title, paragraphs and pipe tables) as HTML."""
    parts: list[str] = []
    block: list[str] = []

    def flush() -> None:
        if not block:
            return
        if block[0].startswith("|"):
            rows = [[c.strip() for c in _CELL.split(line.strip())[1:-1]] for line in block]
            body = [r for r in rows[2:]]  # rows[1] is the |---| rule
            head = "".join(f"<th>{_inline(c)}</th>" for c in rows[0])
            trs = "".join(
                "<tr>" + "".join(f'<td class="{_kind(c)}">{_inline(c)}</td>' for c in r) + "</tr>"
                for r in body
            )
            parts.append(
                f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>{trs}</tbody></table></div>'
            )
        elif block[0].startswith("# "):
            parts.append(f"<h1>{_inline(block[0][2:])}</h1>")
            block[:] = block[1:]
            if block:
                parts.append(f"<p>{_inline(' '.join(block))}</p>")
        else:
            parts.append(f"<p>{_inline(' '.join(block))}</p>")
        block.clear()

    for line in text.splitlines():
        if not line.strip():
            flush()
        elif block and block[0].startswith("|") != line.startswith("|"):
            flush()
            block.append(line)
        else:
            block.append(line)
    flush()
    return "\n".join(parts)


def _kind(cell: str) -> str:
    try:
        float(cell.split(" ")[0])
        return "num"
    except ValueError:
        return "text"


def _cards(rows: list[dict], videos: list[Path | None], out: Path) -> str:
    """The episodes that have a video, as a grid of cards (the video, then scene, agent, outcome and
    clearance under it) with a filter by agent and by outcome."""
    cards: list[str] = []
    for row, video in zip(rows, videos, strict=True):
        if video is None or not Path(video).exists():
            continue
        rel = quote(Path(video).relative_to(out).as_posix())
        preload = "metadata" if len(cards) < PRELOADED else "none"
        outcome = str(row.get("outcome"))
        clearance = row.get("min_clearance")
        said = "clearance -" if clearance is None else f"clearance {float(clearance):.3f} m"
        kind = "outcome-success" if outcome == Outcome.SUCCESS else "outcome-other"
        cards.append(
            f'<div class="card" data-agent="{html.escape(str(row.get("agent")))}" '
            f'data-outcome="{html.escape(outcome)}">'
            f'<video controls muted playsinline preload="{preload}" src="{rel}"></video>'
            f'<div class="caption"><b>{html.escape(str(row.get("scene")))}</b> &middot; '
            f"{html.escape(str(row.get('agent')))}<br>"
            f'<span class="{kind}">{html.escape(outcome)}</span> &middot; {said} &middot; '
            f"{row.get('contacts')} contacts</div></div>"
        )
    if not cards:
        return "<p>No videos were recorded (<code>--no-video</code>).</p>"

    def options(key: str) -> str:
        values = sorted({str(r.get(key)) for r in rows})
        return '<option value="">all</option>' + "".join(
            f'<option value="{html.escape(v)}">{html.escape(v)}</option>' for v in values
        )

    return (
        '<div class="filters">'
        f'<label>agent <select id="filter-agent" onchange="filterCards()">{options("agent")}</select></label>'
        f'<label>outcome <select id="filter-outcome" onchange="filterCards()">{options("outcome")}</select>'
        f'</label><span>showing <span id="shown">{len(cards)} of {len(cards)}</span></span></div>'
        f'<div class="cards">{"".join(cards)}</div>'
    )


def report_html(
    rows: list[dict],
    summary_md: str,
    chart_png: bytes,
    manifest: dict,
    videos: list[Path | None],
    out: Path,
) -> str:
    """The page: ``rows`` (in the CSV's order, typed), the summary's markdown, the episodes' videos as
    cards (filterable), the chart's PNG bytes, the sweep's parameters, and every row in a table linking its
    video (None: no video), all relative to ``out``."""
    from sim.experiments.rows import FIELDS

    chart = base64.b64encode(chart_png).decode("ascii")
    shown = {k: v for k, v in manifest.items() if k not in ("fields", "scenes")}
    params = "".join(
        f'<tr><td class="text">{html.escape(k)}</td>'
        f'<td class="text"><code>{html.escape(json.dumps(v))}</code></td></tr>'
        for k, v in shown.items()
    )
    head = "".join(f"<th>{html.escape(f)}</th>" for f in FIELDS)
    has_video = any(v is not None for v in videos)
    if has_video:
        head += "<th>video</th>"
    trs = []
    for row, video in zip(rows, videos, strict=True):
        cells = []
        for f in FIELDS:
            v = row.get(f)
            text = "" if v is None else str(v)
            cls = "text" if isinstance(v, str) else "num"
            cells.append(f'<td class="{cls}">{html.escape(text)}</td>')
        if has_video:
            if video is not None and Path(video).exists():
                rel = quote(Path(video).relative_to(out).as_posix())
                cells.append(f'<td class="text"><a href="{rel}">{html.escape(Path(video).name)}</a></td>')
            else:
                cells.append('<td class="text">(none)</td>')
        css = ' class="error"' if row.get("outcome") == Outcome.ERROR else ""
        trs.append(f"<tr{css}>{''.join(cells)}</tr>")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>qfree compare: {len(rows)} episodes</title>
<style>{STYLE}</style>
<script>{FILTER_JS}</script>
</head>
<body>
<section id="summary">
{markdown_tables(summary_md)}
</section>
<section id="videos">
<h2>Episodes, as they ran</h2>
{_cards(rows, videos, out)}
</section>
<section id="charts">
<h2>Charts</h2>
<img class="chart" alt="success rate with its Wilson interval and path length over the optimum, by agent"
 src="data:image/png;base64,{chart}">
</section>
<section id="parameters">
<h2>Sweep</h2>
<table>{params}</table>
<p>{len(manifest.get("scenes", []))} scenes; the rows below are episodes.csv's, in its order.</p>
</section>
<section id="episodes">
<h2>Every episode</h2>
<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>
{chr(10).join(trs)}
</tbody></table></div>
</section>
</body>
</html>
"""
