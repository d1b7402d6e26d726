"""``report.html`` of a benchmark: one page that needs no network to view, the failed runs first.

It holds the table (``barn.md``'s or ``dynabarn.md``'s text, as HTML tables), then the videos of the runs
that did not succeed (collided first, then timed out; each run again with its video, its caption saying
whether the run again ended as the logged run did), the figure (the PNG inlined as a ``data:`` URI), the
benchmark's parameters and every run's row. The videos are played from ``videos/`` beside the page
(relative links), so the output folder is what to copy or serve.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from urllib.parse import quote

from sim.benchmarks.barn import STATUSES
from sim.experiments.report import PRELOADED, STYLE, markdown_tables

SAME = ("status", "outcome", "actual_time", "score", "contacts")
"""The cells a run again with its video must repeat for the caption to call it the same run."""


def video_name(row: dict) -> str:
    """A run's video under ``videos/``: ``world_<n>-run_<k>-<agent>.mp4`` (registered agent names only)."""
    return f"world_{row['world']}-run_{row['run']}-{row['agent']}.mp4"


def failed_order(rows) -> list[dict]:
    """The runs that did not succeed, the collisions first, each group in the log's order."""
    _, collided, timed_out = STATUSES
    first = [r for r in rows if r["status"] == collided]
    return first + [r for r in rows if r["status"] == timed_out]


def _card(row: dict, again: dict | None, rel: str, preload: str) -> str:
    same = again is not None and all(again.get(k) == row.get(k) for k in SAME)
    note = "run again: the same run" if same else "run again: it ended differently (see the table)"
    clearance = row.get("min_clearance")
    said = "clearance -" if clearance is None else f"clearance {float(clearance):.3f} m"
    return (
        f'<div class="card"><video controls muted playsinline preload="{preload}" src="{rel}"></video>'
        f'<div class="caption"><b>world {row["world"]}, run {row["run"]}</b> &middot; '
        f"{html.escape(str(row['agent']))}<br>"
        f'<span class="outcome-other">{html.escape(str(row["status"]))}</span> '
        f"({html.escape(str(row['outcome']))}) &middot; {said} &middot; {row.get('contacts')} contacts<br>"
        f"{note}</div></div>"
    )


def report_html(
    rows: list[dict],
    table_md: str,
    figure_png: bytes,
    manifest: dict,
    fields: list[str],
    again: dict[str, dict],
    out: Path,
) -> str:
    """The page: ``rows`` (the log's, typed), the table's markdown, the failed runs' videos (``again``: a
    video's name to the row of the run that recorded it; only those whose file is under ``out/videos``),
    the figure's PNG bytes, the parameters and every row (``fields`` its columns)."""
    cards = []
    for row in failed_order(rows):
        name = video_name(row)
        if name not in again or not (out / "videos" / name).exists():
            continue
        rel = quote(f"videos/{name}")
        cards.append(_card(row, again[name], rel, "metadata" if len(cards) < PRELOADED else "none"))
    failed = len(failed_order(rows))
    if cards:
        shown = f"<p>{len(cards)} of the {failed} runs that did not succeed, run again with a video.</p>"
        videos = shown + f'<div class="cards">{"".join(cards)}</div>'
    elif failed:
        videos = (
            f"<p>{failed} runs did not succeed; none was recorded (--videos 0, or the kinematic world).</p>"
        )
    else:
        videos = "<p>Every run succeeded.</p>"
    figure = base64.b64encode(figure_png).decode("ascii")
    params = "".join(
        f'<tr><td class="text">{html.escape(k)}</td>'
        f'<td class="text"><code>{html.escape(json.dumps(v))}</code></td></tr>'
        for k, v in manifest.items()
        if k not in ("fields", "worlds")
    )
    head = "".join(f"<th>{html.escape(f)}</th>" for f in fields)
    trs = []
    for row in rows:
        cells = []
        for f in fields:
            v = row.get(f)
            cls = "text" if isinstance(v, str) else "num"
            cells.append(f'<td class="{cls}">{html.escape("" if v is None else str(v))}</td>')
        css = ' class="error"' if row.get("status") not in ("succeeded",) else ""
        trs.append(f"<tr{css}>{''.join(cells)}</tr>")
    kind = manifest.get("benchmark", "barn")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>qfree benchmark {html.escape(str(kind))}: {len(rows)} runs</title>
<style>{STYLE}</style>
</head>
<body>
<section id="summary">
{markdown_tables(table_md)}
</section>
<section id="failed">
<h2>The runs that did not succeed</h2>
{videos}
</section>
<section id="figure">
<h2>Score by world</h2>
<img class="chart" alt="each agent's score by world and against the world's difficulty"
 src="data:image/png;base64,{figure}">
</section>
<section id="parameters">
<h2>Benchmark</h2>
<table>{params}</table>
<p>{len(manifest.get("worlds", []))} worlds; the rows below are episodes.csv's, in its order.</p>
</section>
<section id="runs">
<h2>Every run</h2>
<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>
{chr(10).join(trs)}
</tbody></table></div>
</section>
</body>
</html>
"""
