"""Tables that Jupyter shows as tables: the dataset's description and the network summary.

* :class:`Description` is the ``dict`` of :meth:`ds.granstat.describe() <granstat.accessor.GranstatAccessor.describe>`
  (JSON-ready as before) that also renders as HTML: the provenance, then one row per snapshot;
* :func:`snapshot_table_html` renders a Dataset of per-snapshot scalars, such as
  :func:`granstat.network.summary`'s, as one table, a row per variable with its units and a column
  per snapshot: ``summary.granstat`` shows it in Jupyter (``summary`` itself stays a plain
  :class:`xarray.Dataset` with xarray's view).
"""

from __future__ import annotations

import html
import math

import xarray as xr

__all__ = ["Description", "snapshot_table_html", "html_table"]

_STYLE = ("<style>.gs-table table {border-collapse: collapse; font-size: 12px;} "
          ".gs-table th, .gs-table td {padding: 1px 8px; text-align: right; "
          "border-bottom: 1px solid rgba(128,128,128,0.25);} .gs-table .gs-l {text-align: left;} "
          ".gs-table {overflow-x: auto; max-width: 100%;}</style>")


def _cell(value) -> str:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    return html.escape(str(value))


def html_table(header: list[str], rows: list[list], *, caption: str = "", left: int = 0) -> str:
    """An HTML table (the first ``left`` columns left-aligned) in granstat's notebook style."""
    ths = "".join(f"<th class='gs-l'>{html.escape(h)}</th>" if i < left else f"<th>{html.escape(h)}</th>"
                  for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(f"<td class='gs-l'>{_cell(v)}</td>" if i < left else f"<td>{_cell(v)}</td>"
                                    for i, v in enumerate(row)) + "</tr>" for row in rows)
    head = f"<div><b>{html.escape(caption)}</b></div>" if caption else ""
    return f"<div class='gs-table'>{_STYLE}{head}<table><thead><tr>{ths}</tr></thead><tbody>{body}</tbody></table></div>"


class Description(dict):
    """The summary of a contact dataset (:meth:`~granstat.accessor.GranstatAccessor.describe`): a plain
    ``dict`` that Jupyter shows as a table."""

    def _repr_html_(self) -> str:
        facts = [[k.replace("_", " "), self.get(k)] for k in
                 ("source", "snapshots", "contacts", "force_units", "granstat_version", "created") if k in self]
        parts = [html_table(["", ""], facts, caption="granstat contact dataset", left=1)]
        rows = self.get("per_snapshot") or []
        if rows:
            keys = list(rows[0])
            parts.append(html_table(keys, [[row.get(k) for k in keys] for row in rows]))
        return "".join(parts)


def snapshot_table_html(ds: xr.Dataset) -> str:
    """A Dataset of per-snapshot scalars (:func:`granstat.network.summary`) as one HTML table: a row
    per variable with its units, a column per snapshot (what ``summary.granstat`` shows in Jupyter)."""
    n = ds.sizes.get("snapshot", 0)
    snapshots = [str(int(k)) for k in (ds["snapshot"].values if "snapshot" in ds.coords else range(n))]
    rows = []
    for name, variable in ds.data_vars.items():
        if variable.dims != ("snapshot",):
            continue
        units = variable.attrs.get("units", "")
        rows.append([name, "" if units in ("", "1") else units, *variable.values])
    what = "network summary" if "rattler_criterion" in ds.attrs else "per-snapshot values"
    caption = f"granstat {what}: {n} snapshot(s)" + (
        f"; rattlers: {ds.attrs['rattler_criterion']}" if "rattler_criterion" in ds.attrs else "")
    table = html_table(["variable", "units", *[f"snapshot {k}" for k in snapshots]], rows, caption=caption, left=2)
    skipped = ds.attrs.get("skipped")
    note = f"<div>not computed: {html.escape(str(skipped))}</div>" if skipped and skipped != "nothing" else ""
    return table + note
