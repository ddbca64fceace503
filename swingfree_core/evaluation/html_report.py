"""``swingfree compare --html``: one self-contained page for a set of flights.

The page has the summary table of every flight (the columns ``swingfree compare`` prints),
each flight's comparison figure embedded as a base64 PNG, its notes, and the files that could
not be compared. No scripts, fonts or style sheets from elsewhere: the file opens offline and
can be mailed or attached to a lab notebook as it is.
"""

from __future__ import annotations

import base64
import html
from datetime import datetime, timezone
from pathlib import Path

__all__ = ['write_html_report', 'SUMMARY_COLUMNS']

# (header, how to read it off a compare summary)
SUMMARY_COLUMNS = (
    ('flown max [deg]', lambda s: s['flown']['max_swing_deg']),
    ('flown residual [deg]', lambda s: s['flown']['residual_swing_deg']),
    ('flown arrival [s]', lambda s: s['flown']['arrival_time_s']),
    ('predicted max [deg]', lambda s: s['predicted']['max_swing_deg']),
    ('predicted residual [deg]', lambda s: s['predicted']['residual_swing_deg']),
    ('cubic max [deg]', lambda s: s['cubic']['max_swing_deg']),
    ('DP max [deg]', lambda s: s['dp']['max_swing_deg']),
    ('rms error [deg]', lambda s: s['swing_rms_error_deg']),
    ('correlation', lambda s: s['swing_correlation']),
    ('estimate error [deg]', lambda s: s.get('estimate_rms_error_deg')),
)

STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
table { border-collapse: collapse; font-size: 0.9em; margin: 1em 0; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #eef1f5; }
section.flight { border-top: 2px solid #dde; margin-top: 2em; padding-top: 0.5em; }
img { max-width: 100%; border: 1px solid #ddd; }
.note { color: #8a5300; }
.skipped { color: #a00; }
"""


def _cell(value) -> str:
    if isinstance(value, bool) or value is None:
        return '-' if value is None else str(value)
    if isinstance(value, (int, float)):
        return f'{value:.2f}'
    return html.escape(str(value))


def _name(summary: dict) -> str:
    return Path(summary['source']).name


def write_html_report(path: Path, summaries: list[dict], figures: dict[str, bytes],
                      skipped: list[dict], title: str, version: str) -> None:
    """Write the page.

    Parameters
    ----------
    summaries : ``compare_flight(...).summary`` of each flight, in order
    figures : PNG bytes of each flight's comparison figure, by its ``source``
    skipped : ``{'source', 'error'}`` of each file that could not be compared
    """
    head = ''.join(f'<th>{html.escape(h)}</th>' for h, _ in SUMMARY_COLUMNS)
    rows = []
    for s in summaries:
        cells = ''.join(f'<td>{_cell(get(s))}</td>' for _, get in SUMMARY_COLUMNS)
        rows.append(f'<tr><td><a href="#{html.escape(_name(s))}">{html.escape(_name(s))}</a>'
                    f'</td>{cells}</tr>')
    parts = [f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
             f'<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>',
             f'<h1>{html.escape(title)}</h1>',
             f'<p>{len(summaries)} flight(s) compared, {len(skipped)} file(s) skipped; '
             f'swingfree {html.escape(version)}, '
             f'{datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}. Max: largest swing '
             'during the plan; residual: largest in the 3 s after it; rms error and '
             "correlation: flown against predicted swing; estimate error: the node's swing "
             'estimate against mocap.</p>',
             f'<table class="summary"><tr><th>flight</th>{head}</tr>{"".join(rows)}</table>']
    if skipped:
        items = ''.join(f'<li>{html.escape(Path(b["source"]).name)}: '
                        f'{html.escape(b["error"].removeprefix(b["source"] + ": "))}</li>'
                        for b in skipped)
        parts.append(f'<h2>Skipped</h2><ul class="skipped">{items}</ul>')
    for s in summaries:
        name = html.escape(_name(s))
        parts.append(f'<section class="flight" id="{name}"><h2>{name}</h2>'
                     f'<p>goal {html.escape(str(s["goal"]))} m, plan '
                     f'{s["plan_duration_s"]:.2f} s{", log truncated" if s["truncated"] else ""}'
                     '</p>')
        parts += [f'<p class="note">note: {html.escape(n)}</p>' for n in s['notes']]
        png = figures.get(s['source'])
        if png is not None:
            data = base64.b64encode(png).decode('ascii')
            parts.append(f'<img alt="{name}: flown against predicted" '
                         f'src="data:image/png;base64,{data}">')
        parts.append('</section>')
    parts.append('</body></html>\n')
    Path(path).write_text('\n'.join(parts), encoding='utf-8')
