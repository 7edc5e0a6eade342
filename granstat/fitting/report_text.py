"""The report as text: the plain-text table (:meth:`FitReport.format`, ``granstat fit``) and the HTML
table Jupyter shows (:meth:`FitReport._repr_html_`, xarray's pattern)."""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING

import numpy as np

from granstat.fitting.result import CRITERIA, FORMULAS

if TYPE_CHECKING:
    from granstat.fitting.report import FitReport

__all__ = ["number_text", "rank_text", "report_html", "report_text"]


def report_text(report: FitReport, criterion: str = "aic") -> str:
    """A plain-text table of ``report``, sorted by ``criterion`` within each snapshot, with the
    criteria's directions and the formulas (:meth:`FitReport.format`)."""
    table = report.table.copy()
    if table.empty:
        return "(no fits)"
    table["_key"] = table[f"rank_{criterion}"].fillna(np.inf)
    table = table.sort_values(["snapshot", "_key"], kind="stable")
    header = ["snapshot", "model", "ok", "n", "k", "lnL", "AIC", "BIC", "redchi2", "KS", "AD",
              "rAIC", "rBIC", "parameters"]
    lines = []
    for _, row in table.iterrows():
        r = report.result(row["model"], row["snapshot"])
        params = ", ".join(
            f"{p}={number_text(v)}" + (f"±{number_text(r.stderr[p])}" if r.stderr.get(p) is not None
                                and math.isfinite(r.stderr[p]) else "")
            for p, v in r.params.items()
        )
        derived = ", ".join(f"{d}={number_text(v)}" for d, v in r.derived.items() if d not in r.params)
        text = params + (f"; {derived}" if derived else "")
        if not r.success:
            text = f"FAILED: {r.message}"
        lines.append([str(row["snapshot"]), row["model"], "yes" if r.success else "no", str(int(row["nobs"])),
                      str(int(row["nvarys"])), number_text(row["loglik"]), number_text(row["aic"]), number_text(row["bic"]),
                      number_text(row["redchi"]), number_text(row["ks_stat"]), number_text(row["ad_stat"]),
                      rank_text(row["rank_aic"]), rank_text(row["rank_bic"]), text])
    widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(header[:-1])]
    out = ["  ".join(h.rjust(w) for h, w in zip(header[:-1], widths)) + "  " + header[-1]]
    for line in lines:
        out.append("  ".join(v.rjust(w) for v, w in zip(line[:-1], widths)) + "  " + line[-1])
    directions = ", ".join(f"{c}: {d} is better" for c, d in CRITERIA.items())
    out.append(f"method: {report.attrs.get('method', '?')}; sorted by {criterion}; {directions}")
    out.append(FORMULAS)
    return "\n".join(out)


_HTML_STYLE = """<style>
.gs-fit {font-family: var(--jp-code-font-family, monospace); font-size: 12px; line-height: 1.4;}
.gs-fit table {border-collapse: collapse; margin: 2px 0 8px 0;}
.gs-fit th, .gs-fit td {padding: 1px 8px; text-align: right; border-bottom: 1px solid rgba(128,128,128,0.25);}
.gs-fit th {font-weight: bold;} .gs-fit td.gs-l, .gs-fit th.gs-l {text-align: left;}
.gs-fit tr.gs-failed td {color: #a33;} .gs-fit tr.gs-best td {font-weight: bold;}
.gs-fit summary {cursor: pointer;} .gs-fit .gs-note {color: rgba(128,128,128,0.9);}
</style>"""


def report_html(report: FitReport) -> str:
    """The report as HTML for Jupyter (:meth:`FitReport._repr_html_`): one collapsible table per snapshot."""
    esc = html.escape
    table = report.table
    head = (f"<div class='gs-fit'>{_HTML_STYLE}<div><b>granstat.FitReport</b>: {len(report.snapshots)} "
            f"snapshot(s) &times; {len(report.models)} model(s), method {esc(str(report.attrs.get('method', '?')))}"
            + (", mean-one versions" if report.attrs.get("mean_one") else "") + "</div>")
    if table.empty:
        return head + "<div>(no fits)</div></div>"
    columns = ["model", "ok", "n", "k", "lnL", "AIC", "BIC", "&Delta;AIC", "w(AIC)", "rank BIC", "KS", "AD", "mean",
               "parameters"]
    parts = [head]
    for snapshot in report.snapshots:
        rows = table[table["snapshot"] == snapshot].copy()
        rows["_key"] = rows["rank_aic"].fillna(np.inf)
        rows = rows.sort_values("_key", kind="stable")
        body = []
        for _, row in rows.iterrows():
            r = report.result(row["model"], row["snapshot"])
            if r.success:
                params = ", ".join(
                    f"{esc(p)} = {number_text(v)}" + (f" &plusmn; {number_text(r.stderr[p])}" if r.stderr.get(p) is not None
                                               and math.isfinite(r.stderr[p]) else "")
                    for p, v in r.params.items())
            else:
                params = f"failed: {esc(r.message)}"
            css = "gs-failed" if not r.success else ("gs-best" if row["rank_aic"] == 1 else "")
            cells = [esc(r.model), "yes" if r.success else "no", str(int(row["nobs"])), str(int(row["nvarys"])),
                     number_text(row["loglik"]), number_text(row["aic"]), number_text(row["bic"]), number_text(row["delta_aic"]),
                     (f"{row['akaike_weight']:.3f}" if np.isfinite(row["akaike_weight"]) else "-"),
                     rank_text(row["rank_bic"]), number_text(row["ks_stat"]), number_text(row["ad_stat"]),
                     number_text(row["mean"]) if "mean" in row else "-"]
            tds = "".join(f"<td class='gs-l'>{c}</td>" if i == 0 else f"<td>{c}</td>" for i, c in enumerate(cells))
            body.append(f"<tr class='{css}' title='{esc(r.message, quote=True)}'>{tds}<td class='gs-l'>{params}</td></tr>")
        ths = "".join(f"<th class='gs-l'>{c}</th>" if c in ("model", "parameters") else f"<th>{c}</th>"
                      for c in columns)
        label = "snapshot" if snapshot is not None else "sample"
        parts.append(f"<details open><summary>{label} {esc(str(snapshot)) if snapshot is not None else ''} "
                     f"({len(rows)} model(s); best by AIC: "
                     f"{esc(str(rows.iloc[0]['model'])) if np.isfinite(rows.iloc[0]['_key']) else 'none'})</summary>"
                     f"<table><thead><tr>{ths}</tr></thead><tbody>{''.join(body)}</tbody></table></details>")
    directions = ", ".join(f"{c}: {d} is better" for c, d in CRITERIA.items())
    parts.append(f"<div class='gs-note'>{esc(directions)}<br>{esc(FORMULAS)}</div></div>")
    return "".join(parts)


def number_text(value) -> str:
    """A number with 5 significant digits (``-`` for None, ``nan``/``inf`` spelled out)."""
    if value is None:
        return "-"
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return f"{value:.5g}"


def rank_text(value) -> str:
    """A rank as an integer, ``-`` where there is none."""
    return "-" if not np.isfinite(value) else str(int(value))
