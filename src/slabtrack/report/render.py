"""Render report sections as one self-contained HTML file (figures embedded as base64 PNG) and as
Markdown (figures written next to it under ``figures/``)."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from slabtrack.io.atomic import write_atomic, write_text_atomic
from slabtrack.report.model import Section, Table


def fmt(value: Any) -> str:
    """Cell text: floats with 4 significant digits, the rest as text."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != value:
            return "n/a"
        return f"{value:.4g}"
    return str(value)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:2px solid #ccd;padding-bottom:.2em;margin-top:2em}h3{font-size:1.05em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.9em}
th,td{border:1px solid #ccd;padding:.25em .6em;text-align:right}th{background:#eef}
td:first-child,th:first-child{text-align:left}
td.yes{background:#e6f6e6}ul.why{font-size:.88em;color:#8a1f1f;margin:-.6em 0 1em}td.NO{background:#fde2e2;font-weight:bold}
.unavailable{background:#fff4d6;border-left:4px solid #e0a800;padding:.5em 1em}
.note{color:#444;font-size:.92em}figure{margin:1em 0}figcaption{font-size:.88em;color:#444}
img{max-width:100%}pre{background:#f6f6f8;padding:.6em;overflow-x:auto;font-size:.8em}
"""


def _html_table(t: Table) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in t.columns)
    body = []
    for row in t.rows:
        cells = []
        for v in row:
            text = fmt(v)
            cls = f' class="{text}"' if text in ("yes", "NO") else ""
            cells.append(f"<td{cls}>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    notes = f'<p class="note">{html.escape(t.notes)}</p>' if t.notes else ""
    why = "".join(f"<li><b>NO</b> — {html.escape(fmt(t.rows[k][0]))}: {html.escape(r)}</li>"
                  for k, r in sorted(t.reasons.items()))
    why = f"<ul class='why'>{why}</ul>" if why else ""
    return f"<h3>{html.escape(t.title)}</h3><table><tr>{head}</tr>{''.join(body)}</table>{why}{notes}"


def scorecard(sections: Sequence[Section]) -> Table:
    """One row per section: comparisons with the paper's numbers within target (N of M), the paper's
    statements that hold in ours, and the NOs (each explained where it appears)."""
    rows = []
    for s in sections:
        if not s.available:
            rows.append([s.title, "not available", "–", s.reason])
            continue
        ok, n = s.score("comparison")
        sok, sn = s.score("statement")
        nos = sum(len(t.nos()) for t in s.tables)
        rows.append([s.title, f"{ok} of {n}" if n else "–", f"{sok} of {sn}" if sn else "–",
                     f"{nos} (reasons beside them)" if nos else "none"])
    return Table("Scorecard", ["section", "within target", "paper statements holding", "NO"], rows)


def _html_scorecard(sections: Sequence[Section]) -> str:
    t = scorecard(sections)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in t.columns)
    body = []
    for s, row in zip(sections, t.rows, strict=True):
        link = f"<a href='#{s.key}'>{html.escape(row[0])}</a>"
        body.append("<tr><td>" + link + "</td>" + "".join(f"<td>{html.escape(fmt(v))}</td>" for v in row[1:]) + "</tr>")
    return (f"<h2 id='scorecard'>Scorecard</h2><table><tr>{head}</tr>{''.join(body)}</table>"
            "<p class='note'>Within target: our value against the paper's under the section's documented "
            "criterion (docs/verification.md, Reproduction targets); every NO carries its reason below "
            "its table.</p>")


def to_html(title: str, sections: Sequence[Section], metadata: dict[str, Any]) -> str:
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    parts.append(_html_scorecard(sections))
    parts.append("<h2>Contents</h2><ul>")
    for s in sections:
        state = "" if s.available else " — not available"
        parts.append(f"<li><a href='#{s.key}'>{html.escape(s.title)}</a>{state}</li>")
    parts.append("<li><a href='#metadata'>Run metadata</a></li></ul>")
    for s in sections:
        parts.append(f"<h2 id='{s.key}'>{html.escape(s.title)}</h2>")
        parts.append(f"<p class='note'>Paper: {html.escape(s.paper_ref)}"
                     + (f" · section time {s.wall_time_s:.1f} s" if s.available else "") + "</p>")
        if not s.available:
            parts.append(f"<p class='unavailable'>not available: {html.escape(s.reason)}</p>")
            continue
        for n in s.notes:
            parts.append(f"<p class='note'>{html.escape(n)}</p>")
        for t in s.tables:
            parts.append(_html_table(t))
        for f in s.figures:
            data = base64.b64encode(f.png).decode()
            parts.append(f"<figure><img alt='{html.escape(f.title)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption><b>{html.escape(f.title)}.</b> {html.escape(f.caption)}</figcaption></figure>")
    parts.append("<h2 id='metadata'>Run metadata</h2>")
    parts.append(_html_table(metadata_table(metadata)))
    cfg = json.dumps(metadata.get("config", {}), indent=1)
    parts.append(f"<h3>Configuration</h3><pre>{html.escape(cfg)}</pre></body></html>")
    return "".join(parts)


def _md_cell(v: Any) -> str:
    return fmt(v).replace("|", "\\|").replace("\n", " ")


def _md_table(t: Table) -> str:
    lines = [f"### {t.title}", "", "| " + " | ".join(_md_cell(c) for c in t.columns) + " |",
             "|" + "|".join("---" for _ in t.columns) + "|"]
    lines += ["| " + " | ".join(_md_cell(v) for v in row) + " |" for row in t.rows]
    if t.reasons:
        lines += [""] + [f"* **NO** — {_md_cell(t.rows[k][0])}: {r}" for k, r in sorted(t.reasons.items())]
    if t.notes:
        lines += ["", f"*{t.notes}*"]
    return "\n".join(lines) + "\n"


def to_markdown(title: str, sections: Sequence[Section], metadata: dict[str, Any], figure_dir: str) -> str:
    card = scorecard(sections)
    card.rows = [[f"[{r[0]}](#{s.key})", *r[1:]] for s, r in zip(sections, card.rows, strict=True)]
    out = [f"# {title}", "", _md_table(card).replace("### Scorecard", "## Scorecard", 1)]
    for s in sections:
        out += [f'<a id="{s.key}"></a>', "", f"## {s.title}", "", f"Paper: {s.paper_ref}" + (f" · section time {s.wall_time_s:.1f} s"
                                                               if s.available else ""), ""]
        if not s.available:
            out += [f"> **not available:** {s.reason}", ""]
            continue
        out += [n + "\n" for n in s.notes]
        out += [_md_table(t) for t in s.tables]
        for f in s.figures:
            out += [f"![{f.title}]({figure_dir}/{f.name}.png)", "", f"*{f.title}.* {f.caption}", ""]
    out += ["## Run metadata", "", _md_table(metadata_table(metadata))]
    return "\n".join(out)


def metadata_table(metadata: dict[str, Any]) -> Table:
    rows = [[k, v if not isinstance(v, (dict, list)) else json.dumps(v)]
            for k, v in metadata.items() if k != "config"]
    return Table("Metadata", ["item", "value"], rows)


def write_report(
    out_dir: Path, title: str, sections: Sequence[Section], metadata: dict[str, Any], formats: Sequence[str]
) -> list[Path]:
    """Write ``report.html`` / ``report.md`` (+ ``figures/*.png``) and ``metadata.json``; returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    if "html" in formats:
        files.append(write_text_atomic(out_dir / "report.html", to_html(title, sections, metadata)))
    if "markdown" in formats:
        fig_dir = out_dir / "figures"
        fig_dir.mkdir(exist_ok=True)
        for s in sections:
            for f in s.figures:
                write_atomic(fig_dir / f"{f.name}.png", lambda p, data=f.png: p.write_bytes(data))
        files.append(write_text_atomic(out_dir / "report.md", to_markdown(title, sections, metadata, "figures")))
    files.append(write_text_atomic(out_dir / "metadata.json", json.dumps(metadata, indent=1, default=str)))
    return files  # with the user's umask, as every file of slabtrack.io.atomic
