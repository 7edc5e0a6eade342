"""The report as text: the plain-text table (:meth:`FitReport.format`, ``granstat fit``) and the HTML
table Jupyter shows (:meth:`FitReport._repr_html_`, xarray's pattern)."""

from __future__ import annotations

import html
import math
import textwrap
from typing import TYPE_CHECKING

import numpy as np

from granstat.fitting.result import CRITERIA, FORMULAS

if TYPE_CHECKING:
    from granstat.fitting.report import FitReport

__all__ = ["number_text", "rank_text", "report_html", "report_text", "snapshot_label"]


def snapshot_label(entry: dict, snapshot) -> str:
    """"snapshot 1 (load 490 N, timestep 120000)": a snapshot with what its dataset says of it."""
    if snapshot is None:
        return "sample"
    said = []
    if entry.get("applied_load") is not None:
        said.append(f"load {entry['applied_load']:.4g} N")
    if entry.get("timestep") is not None:
        said.append(f"timestep {int(entry['timestep'])}")
    return f"snapshot {snapshot}" + (f" ({', '.join(said)})" if said else "")


#: Width of the default table of ``report.format()`` / ``granstat fit`` (``wide=True``: one line per row).
TABLE_WIDTH = 120

MEAN_INF_NOTE = ("mean=inf: the fitted law's power-law tail P(f) ~ f^-(1+r) has r <= 1, so its mean diverges, "
                 "while the data's f = F/<F> has mean 1 (docs/fitting.md, 'Means that do not exist'; "
                 "mean_one=True fits only laws with mean 1)")
AT_BOUND_NOTE = ("(at bound): the optimum lies on the parameter's bound, where the curvature gives no "
                 "standard error; see the table's *_ci_low/*_ci_high for the interval")


def report_text(report: FitReport, criterion: str = "aic", *, wide: bool = False,
                width: int = TABLE_WIDTH) -> str:
    """A plain-text table of ``report``, sorted by ``criterion`` within each snapshot, with the
    criteria's directions and the formulas (:meth:`FitReport.format`).

    The default layout is one block per snapshot (its label, load and timestep, and how many of its
    contacts were fitted), one row per model and the parameters in one column, wrapped to ``width``
    characters; ``wide=True`` gives one line per (snapshot, model) with every column.  Both flag a
    parameter whose optimum is on a bound ``(at bound)`` and explain ``mean=inf`` in a footnote; with
    bootstrap p-values they show the ``pKS`` and ``pAD`` columns.
    """
    table = report.table.copy()
    if table.empty:
        return "(no fits)"
    table["_key"] = table[f"rank_{criterion}"].fillna(np.inf)
    table = table.sort_values(["snapshot", "_key"], kind="stable")
    pvalues = bool(np.isfinite(table[["ks_pvalue", "ad_pvalue"]].to_numpy(dtype=float)).any())
    notes: set[str] = set()
    out = _wide_lines(report, table, pvalues, notes) if wide else _block_lines(report, table, pvalues, notes, width)
    directions = ", ".join(f"{c}: {d} is better" for c, d in CRITERIA.items())
    footer = [f"method: {report.attrs.get('method', '?')}; sorted by {criterion}; {directions}", FORMULAS]
    if not wide:
        footer.insert(0, "dAIC: AIC minus the snapshot's best; w(AIC): Akaike weight; rBIC: rank by BIC"
                      + ("; pKS, pAD: parametric-bootstrap p-values" if pvalues else ""))
    if report.attrs.get("left_out"):
        footer.append(f"left out: {report.attrs['left_out']}")
    footer += [note for note in (AT_BOUND_NOTE, MEAN_INF_NOTE) if note in notes]
    for text in footer:
        out.extend(textwrap.wrap(text, width, subsequent_indent="  ") if not wide else [text])
    return "\n".join(out)


def _parameter_items(r, notes: set, digits: int = 5) -> list[str]:
    """``["k=0.996±0.026", "c=0.001 (at bound)", ...; derived values]`` of one result."""
    if not r.success:
        return [f"FAILED: {r.message}"]
    at_bound = set(r.info.get("at_bound", []))
    items = []
    for p, v in r.params.items():
        se = r.stderr.get(p)
        if p in at_bound:
            items.append(f"{p}={number_text(v, digits)} (at bound)")
            notes.add(AT_BOUND_NOTE)
        elif se is not None and math.isfinite(se):
            items.append(f"{p}={number_text(v, digits)}±{number_text(se, max(2, digits - 3))}")
        else:
            items.append(f"{p}={number_text(v, digits)}" + (" (fixed)" if p not in r.free else ""))
    derived = [f"{d}={number_text(v, digits)}" for d, v in r.derived.items() if d not in r.params]
    if r.derived.get("mean") is not None and math.isinf(r.derived["mean"]):
        notes.add(MEAN_INF_NOTE)
    if derived:
        items[-1] += ";"
        items.extend(derived)
    return items


def _wrap(items: list[str], room: int) -> list[str]:
    """Items joined with ", " into lines of at most ``room`` characters (an item longer than that alone)."""
    lines, line = [], ""
    for item in items:
        piece = item if not line else f"{line}, {item}" if not line.endswith(";") else f"{line} {item}"
        if line and len(piece) > room - 1:  # room for the comma that ends a wrapped line
            lines.append(line + ("," if not line.endswith(";") else ""))
            line = item
        else:
            line = piece
    lines.append(line)
    return lines


def _block_lines(report, table, pvalues, notes, width) -> list[str]:
    header = ["rank", "model", "k", "AIC", "dAIC", "w(AIC)", "rBIC", "KS", "AD"]
    if pvalues:
        header += ["pKS", "pAD"]
    out = []
    for snapshot, rows in table.groupby("snapshot", sort=False, dropna=False):
        first = rows.iloc[0]
        entry = report.data.get(first["snapshot"], {})
        n, total = int(first["nobs"]), int(first["n_total"])
        kept = f"{n} of {total} forces fitted ({100.0 * n / total:.3g} %)" if total and n != total else f"n = {n}"
        zeros = int(first["n_zero"]) if np.isfinite(first["n_zero"]) else 0
        if zeros and n != total:
            kept += f"; {zeros} zero force{'s' if zeros > 1 else ''} left out"
        lines = []
        for _, row in rows.iterrows():
            r = report.result(row["model"], row["snapshot"])
            cells = [rank_text(row["_key"]),
                     row["model"], str(int(row["nvarys"])), number_text(row["aic"]),
                     number_text(row["delta_aic"], 3),
                     (f"{row['akaike_weight']:.2f}" if np.isfinite(row["akaike_weight"]) else "-"),
                     rank_text(row["rank_bic"]), number_text(row["ks_stat"], 3), number_text(row["ad_stat"], 3)]
            if pvalues:
                cells += [number_text(row["ks_pvalue"], 2), number_text(row["ad_pvalue"], 2)]
            lines.append((cells, _parameter_items(r, notes, digits=4)))
        widths = [max(len(h), *(len(c[i]) for c, _ in lines)) for i, h in enumerate(header)]
        left = {1}
        def row_text(cells):
            return "  ".join(c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))
        indent = sum(widths) + 2 * len(widths)
        room = max(width - indent, 28)
        if width - indent < 28:  # too narrow: the parameters go on lines of their own
            indent, room = 6, width - 6
        out.append(f"{snapshot_label(entry, snapshot)}: {kept}")
        out.append(row_text(header) + ("  parameters" if indent > 6 else ""))
        for cells, items in lines:
            wrapped = _wrap(items, room)
            if indent > 6:
                out.append(row_text(cells) + "  " + wrapped[0])
                out.extend(" " * indent + line for line in wrapped[1:])
            else:
                out.append(row_text(cells))
                out.extend(" " * indent + line for line in wrapped)
        out.append("")
    return out


def _wide_lines(report, table, pvalues, notes) -> list[str]:
    header = ["snapshot", "load", "timestep", "model", "ok", "n", "n_total", "k", "lnL", "AIC", "BIC", "redchi2",
              "KS", "AD"] + (["pKS", "pAD"] if pvalues else []) + ["rAIC", "rBIC", "parameters"]
    lines = []
    for _, row in table.iterrows():
        r = report.result(row["model"], row["snapshot"])
        cells = [str(row["snapshot"]), number_text(row.get("applied_load")), _int_text(row.get("timestep")),
                 row["model"], "yes" if r.success else "no", str(int(row["nobs"])), str(int(row["n_total"])),
                 str(int(row["nvarys"])), number_text(row["loglik"]), number_text(row["aic"]),
                 number_text(row["bic"]), number_text(row["redchi"]), number_text(row["ks_stat"]),
                 number_text(row["ad_stat"])]
        if pvalues:
            cells += [number_text(row["ks_pvalue"], 3), number_text(row["ad_pvalue"], 3)]
        cells += [rank_text(row["rank_aic"]), rank_text(row["rank_bic"]),
                  _wrap(_parameter_items(r, notes), 10**6)[0]]
        lines.append(cells)
    widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(header[:-1])]
    out = ["  ".join(h.rjust(w) for h, w in zip(header[:-1], widths)) + "  " + header[-1]]
    for line in lines:
        out.append("  ".join(v.rjust(w) for v, w in zip(line[:-1], widths)) + "  " + line[-1])
    return out


def _int_text(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return str(int(value))


_HTML_STYLE = """<style>
.gs-fit {font-family: var(--jp-code-font-family, monospace); font-size: 12px; line-height: 1.4;}
.gs-fit {overflow-x: auto; max-width: 100%;}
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
    pvalues = bool(np.isfinite(table[["ks_pvalue", "ad_pvalue"]].to_numpy(dtype=float)).any())
    columns = ["model", "ok", "n", "n_total", "k", "lnL", "AIC", "BIC", "&Delta;AIC", "w(AIC)", "rank BIC", "KS", "AD",
               *(["p(KS)", "p(AD)"] if pvalues else []), "mean", "parameters"]
    notes: set[str] = set()
    parts = [head]
    for snapshot in report.snapshots:
        rows = table[table["snapshot"] == snapshot].copy()
        rows["_key"] = rows["rank_aic"].fillna(np.inf)
        rows = rows.sort_values("_key", kind="stable")
        body = []
        for _, row in rows.iterrows():
            r = report.result(row["model"], row["snapshot"])
            params = esc(_wrap(_parameter_items(r, notes), 10**6)[0]).replace("±", "&plusmn;")
            css = "gs-failed" if not r.success else ("gs-best" if row["rank_aic"] == 1 else "")
            cells = [esc(r.model), "yes" if r.success else "no", str(int(row["nobs"])), str(int(row["n_total"])),
                     str(int(row["nvarys"])),
                     number_text(row["loglik"]), number_text(row["aic"]), number_text(row["bic"]), number_text(row["delta_aic"]),
                     (f"{row['akaike_weight']:.3f}" if np.isfinite(row["akaike_weight"]) else "-"),
                     rank_text(row["rank_bic"]), number_text(row["ks_stat"]), number_text(row["ad_stat"]),
                     *([number_text(row["ks_pvalue"], 3), number_text(row["ad_pvalue"], 3)] if pvalues else []),
                     number_text(row["mean"]) if "mean" in row else "-"]
            tds = "".join(f"<td class='gs-l'>{c}</td>" if i == 0 else f"<td>{c}</td>" for i, c in enumerate(cells))
            body.append(f"<tr class='{css}' title='{esc(r.message, quote=True)}'>{tds}<td class='gs-l'>{params}</td></tr>")
        ths = "".join(f"<th class='gs-l'>{c}</th>" if c in ("model", "parameters") else f"<th>{c}</th>"
                      for c in columns)
        label = snapshot_label(report.data.get(snapshot, {}), snapshot)
        parts.append(f"<details open><summary>{esc(label)} "
                     f"({len(rows)} model(s); best by AIC: "
                     f"{esc(str(rows.iloc[0]['model'])) if np.isfinite(rows.iloc[0]['_key']) else 'none'})</summary>"
                     f"<table><thead><tr>{ths}</tr></thead><tbody>{''.join(body)}</tbody></table></details>")
    directions = ", ".join(f"{c}: {d} is better" for c, d in CRITERIA.items())
    extra = ([report.attrs["left_out"]] if report.attrs.get("left_out") else []) + [
        note for note in (AT_BOUND_NOTE, MEAN_INF_NOTE) if note in notes]
    parts.append(f"<div class='gs-note'>{esc(directions)}<br>{esc(FORMULAS)}"
                 + "".join(f"<br>{esc(text)}" for text in extra) + "</div></div>")
    return "".join(parts)


def number_text(value, digits: int = 5) -> str:
    """A number with ``digits`` significant digits (``-`` for None, ``nan``/``inf`` spelled out)."""
    if value is None:
        return "-"
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return f"{value:.{digits}g}"


def rank_text(value) -> str:
    """A rank as an integer, ``-`` where there is none."""
    return "-" if not np.isfinite(value) else str(int(value))
