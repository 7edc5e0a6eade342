"""The goodness-of-fit report: one row per (snapshot, model), ranked by each criterion.

:class:`FitReport` holds the :class:`~granstat.fitting.FitResult` objects of a
:func:`granstat.fitting` call and the data they were fitted to, and gives them
as a :class:`pandas.DataFrame` (:attr:`FitReport.table`), an
:class:`xarray.Dataset` with dims ``snapshot``, ``model``, ``param``
(:meth:`FitReport.to_xarray`), CSV, netCDF, JSON and a figure.

Criteria and their direction (``CRITERIA``): ``aic``, ``bic``, ``chi2``,
``ks_stat`` and ``ad_stat`` are better when lower; ``loglik``, ``ks_pvalue``
and ``ad_pvalue`` when higher.  ``rank_<criterion>`` is 1 for the best
successful fit of a snapshot (ties share the lower rank); failed fits get
no rank.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pandas as pd
import xarray as xr

from granstat._output import atomic_output
from granstat.dataset import write_netcdf
from granstat.errors import InputError
from granstat.fitting.report_text import report_html, report_text, snapshot_label
from granstat.fitting.result import CRITERIA, FORMULAS, FitResult

__all__ = ["FitReport", "CRITERIA", "STAT_COLUMNS", "SNAPSHOT_COLUMNS", "snapshot_label"]

STAT_COLUMNS = ("nobs", "nvarys", "loglik", "aic", "bic", "chi2", "redchi", "nfree", "ks_stat", "ks_pvalue",
                "ad_stat", "ad_pvalue", "n_zero")

_STAT_ATTRS = {
    "nobs": ("1", "number of observations n (forces, or the sum of the counts for a binned fit)"),
    "n_total": ("1", "forces of the snapshot before any was left out (walls, rattlers, zero forces)"),
    "nvarys": ("1", "number of free (varied) parameters k; lmfit's nvarys"),
    "loglik": ("1", "maximized log-likelihood ln L"),
    "aic": ("1", "Akaike information criterion 2k - 2 ln L (lower is better)"),
    "bic": ("1", "Bayesian information criterion k ln n - 2 ln L (lower is better)"),
    "chi2": ("1", "Pearson chi-square of the binned estimate, sum (O - E)^2 / E, bins pooled to E >= 5; "
                  "lmfit's chisqr"),
    "redchi": ("1", "reduced chi-square chi2 / nfree; lmfit's redchi"),
    "nfree": ("1", "degrees of freedom of chi2, pooled bins minus k; lmfit's nfree (data points minus nvarys)"),
    "ks_stat": ("1", "Kolmogorov-Smirnov statistic"),
    "ks_pvalue": ("1", "parametric-bootstrap p-value of the KS statistic (NaN without bootstrap)"),
    "ad_stat": ("1", "Anderson-Darling statistic A^2"),
    "ad_pvalue": ("1", "parametric-bootstrap p-value of A^2 (NaN without bootstrap)"),
    "n_zero": ("1", "zero forces in the sample (left out of the likelihood with zeros='drop')"),
}

#: Per-snapshot columns of the table where the dataset has them: the load (N) and the source's step counter.
SNAPSHOT_COLUMNS = ("applied_load", "timestep")


def _contacts_before(entry: dict, result: FitResult) -> float:
    """The forces of a snapshot before any were left out (walls, rattlers, zeros): the table's ``n_total``."""
    if entry.get("n_contacts") is not None:
        return float(entry["n_contacts"])
    if entry.get("n_total") is not None:  # a binned P(f): its N
        return float(entry["n_total"])
    return float(result.nobs + (result.n_zero or 0))


def _rank(values: np.ndarray, direction: str) -> np.ndarray:
    out = np.full(values.shape, np.nan)
    ok = np.isfinite(values)
    if not ok.any():
        return out
    key = values[ok] if direction == "lower" else -values[ok]
    out[ok] = pd.Series(key).rank(method="min").to_numpy()
    return out


class FitReport:
    """Fits of several models to one or more snapshots.

    Attributes
    ----------
    results
        The :class:`FitResult` objects, in (snapshot, model) order.
    data
        ``snapshot -> {"forces": array or None, "edges": array, "counts": array, "n_total": float}``:
        what each snapshot's models were fitted to (for plots).
    attrs
        Provenance: method, source, options.
    """

    criteria = CRITERIA

    def __init__(self, results: list[FitResult], data: dict | None = None, attrs: dict | None = None,
                 model_objects: dict | None = None) -> None:
        self.results = list(results)
        #: the fitted model instances by name (plots use them, so unregistered models draw too)
        self.model_objects = dict(model_objects or {})
        self.data = dict(data or {})
        self.attrs = dict(attrs or {})
        self._table: pd.DataFrame | None = None

    # ------------------------------------------------------------------ access
    def __len__(self) -> int:
        return len(self.results)

    def __iter__(self):
        return iter(self.results)

    @property
    def models(self) -> list[str]:
        return list(dict.fromkeys(r.model for r in self.results))

    @property
    def snapshots(self) -> list[int]:
        return list(dict.fromkeys(r.snapshot for r in self.results))

    def result(self, model: str, snapshot: int | None = None) -> FitResult:
        """The result of ``model`` on ``snapshot`` (default: the first snapshot)."""
        snapshot = self.snapshots[0] if snapshot is None else snapshot
        for r in self.results:
            if r.model == model and r.snapshot == snapshot:
                return r
        raise InputError(f"no fit of model {model!r} on snapshot {snapshot}; models: {', '.join(self.models)}",
                         parameter="model")

    def best(self, criterion: str = "aic", snapshot: int | None = None) -> FitResult:
        """The best successful fit of a snapshot by ``criterion`` (see :data:`CRITERIA`)."""
        if criterion not in CRITERIA:
            raise InputError(f"unknown criterion {criterion!r}; criteria: {', '.join(CRITERIA)}",
                             parameter="criterion")
        table = self.table
        snapshot = self.snapshots[0] if snapshot is None else snapshot
        rows = table[(table["snapshot"] == snapshot) & table[f"rank_{criterion}"].notna()]
        if rows.empty:
            raise InputError(f"no successful fit with a finite {criterion} on snapshot {snapshot}",
                             parameter="criterion")
        return self.result(rows.sort_values(f"rank_{criterion}").iloc[0]["model"], snapshot)

    def winners(self) -> pd.DataFrame:
        """One row per snapshot: the best model by AIC and by BIC, the AIC winner's Akaike weight and
        the Delta AIC / Delta BIC of the runner-up (the evidence between the two best)."""
        table = self.table
        rows = []
        for snapshot in self.snapshots:
            part = table[(table["snapshot"] == snapshot) & table["success"]]
            row = {"snapshot": snapshot}
            for criterion in ("aic", "bic"):
                ranked = part.dropna(subset=[criterion]).sort_values(criterion)
                row[f"winner_{criterion}"] = ranked["model"].iloc[0] if len(ranked) else None
                row[f"runner_up_{criterion}"] = ranked["model"].iloc[1] if len(ranked) > 1 else None
                row[f"margin_{criterion}"] = (float(ranked[criterion].iloc[1] - ranked[criterion].iloc[0])
                                              if len(ranked) > 1 else math.nan)
            best = part[part["model"] == row["winner_aic"]]
            row["akaike_weight"] = float(best["akaike_weight"].iloc[0]) if len(best) else math.nan
            rows.append(row)
        return pd.DataFrame(rows)

    # ------------------------------------------------------------------ table
    @property
    def table(self) -> pd.DataFrame:
        """One row per (snapshot, model): statistics, ranks, parameters, errors, intervals, derived values."""
        if self._table is None:
            self._table = self._build_table()
        return self._table

    def _build_table(self) -> pd.DataFrame:
        rows = []
        for r in self.results:
            row = {"snapshot": r.snapshot, "model": r.model, "method": r.method, "success": r.success,
                   "mean_one": bool(r.info.get("mean_one", False))}
            entry = self.data.get(r.snapshot, {})
            for name in SNAPSHOT_COLUMNS:
                if name in entry:
                    row[name] = entry[name]
            for name in STAT_COLUMNS:
                row[name] = getattr(r, name)
                if name == "nobs":
                    row["n_total"] = int(_contacts_before(entry, r))
            for p, v in r.params.items():
                row[p] = v
                row[f"{p}_stderr"] = r.stderr.get(p) if r.stderr.get(p) is not None else math.nan
                row[f"{p}_ci_low"] = r.ci_low.get(p, math.nan)
                row[f"{p}_ci_high"] = r.ci_high.get(p, math.nan)
            for d, v in r.derived.items():
                if d not in r.params:
                    row[d] = v
                    row[f"{d}_stderr"] = r.derived_stderr.get(d, math.nan)
            row["ci_method"] = r.ci_method
            row["message"] = r.message
            rows.append(row)
        table = pd.DataFrame(rows)
        if table.empty:
            return table
        for criterion, direction in CRITERIA.items():
            ranks = np.full(len(table), np.nan)
            for _, index in table.groupby("snapshot", dropna=False).groups.items():
                values = table.loc[index, criterion].to_numpy(dtype=float)
                values = np.where(table.loc[index, "success"].to_numpy(dtype=bool), values, np.nan)
                ranks[np.asarray(table.index.get_indexer(index))] = _rank(values, direction)
            table[f"rank_{criterion}"] = ranks
        # evidence between the models of a snapshot: differences to the best and Akaike weights
        for criterion in ("aic", "bic"):
            table[f"delta_{criterion}"] = np.nan
        table["akaike_weight"] = np.nan
        for _, index in table.groupby("snapshot", dropna=False).groups.items():
            ok = table.loc[index, "success"].to_numpy(dtype=bool)
            for criterion in ("aic", "bic"):
                values = np.where(ok, table.loc[index, criterion].to_numpy(dtype=float), np.nan)
                if np.any(np.isfinite(values)):
                    table.loc[index, f"delta_{criterion}"] = values - np.nanmin(values)
            delta = table.loc[index, "delta_aic"].to_numpy(dtype=float)
            if np.any(np.isfinite(delta)):
                weights = np.where(np.isfinite(delta), np.exp(-0.5 * np.nan_to_num(delta, nan=np.inf)), 0.0)
                table.loc[index, "akaike_weight"] = np.where(np.isfinite(delta), weights / weights.sum(), np.nan)
        # order: identification, statistics, ranks, then parameters
        stats = [c for name in STAT_COLUMNS for c in ((name, "n_total") if name == "nobs" else (name,))]
        first = ["snapshot", *[c for c in SNAPSHOT_COLUMNS if c in table], "model", "method", "success", "mean_one",
                 *stats, *[f"rank_{c}" for c in CRITERIA], "delta_aic", "delta_bic", "akaike_weight"]
        rest = [c for c in table.columns if c not in first and c not in ("ci_method", "message")]
        table = table[first + rest + ["ci_method", "message"]]
        table.attrs.update(criteria=dict(CRITERIA), formulas=FORMULAS, **self.attrs)
        return table

    def to_csv(self, path: str | os.PathLike, *, inputs=(), **kwargs) -> None:
        """Write :attr:`table` as CSV (first lines ``# criterion: direction`` comments are not added).

        Written atomically (:func:`granstat._output.atomic_output`); ``inputs``
        (keyword) lists files the output must not replace.
        """
        table = self.table
        if hasattr(path, "write"):  # an open text stream (sys.stdout, io.StringIO): nothing to replace
            table.to_csv(path, index=False, **kwargs)
            return
        with atomic_output(path, inputs=inputs, parameter="path") as tmp:
            table.to_csv(tmp, index=False, **kwargs)

    def to_json(self) -> list[dict]:
        """One JSON-ready object per (snapshot, model) (``granstat fit --format json``), ranks included."""
        out = []
        table = self.table
        for i, r in enumerate(self.results):
            obj = r.as_json()
            obj["n_total"] = int(table["n_total"].iloc[i])
            obj["rank"] = {c: (None if not np.isfinite(table[f"rank_{c}"].iloc[i]) else int(table[f"rank_{c}"].iloc[i]))
                           for c in CRITERIA}
            out.append(obj)
        return out

    # ------------------------------------------------------------------ xarray
    def to_xarray(self) -> xr.Dataset:
        """An :class:`xarray.Dataset` with dims ``snapshot``, ``model``, ``param``.

        ``value``, ``stderr``, ``ci_low``, ``ci_high`` (snapshot, model, param);
        ``param_kind`` (model, param): ``free``, ``fixed``, ``derived`` or empty;
        every statistic and rank (snapshot, model); ``success`` (0/1) and ``message``.
        """
        snapshots = [(-1 if s is None else int(s)) for s in self.snapshots]
        models = self.models
        params: list[str] = []
        for r in self.results:
            for p in list(r.params) + list(r.derived):
                if p not in params:
                    params.append(p)
        shape3 = (len(snapshots), len(models), len(params))
        arrays = {name: np.full(shape3, np.nan) for name in ("value", "stderr", "ci_low", "ci_high")}
        kind = np.full((len(models), len(params)), "", dtype=object)
        shape2 = (len(snapshots), len(models))
        stats = {name: np.full(shape2, np.nan) for name in STAT_COLUMNS}
        n_total = np.full(shape2, np.nan)
        ranks = {c: np.full(shape2, np.nan) for c in CRITERIA}
        success = np.zeros(shape2, dtype=np.int8)
        message = np.full(shape2, "", dtype=object)
        table = self.table
        for i, r in enumerate(self.results):
            a = snapshots.index(-1 if r.snapshot is None else int(r.snapshot))
            b = models.index(r.model)
            for p, v in r.params.items():
                c = params.index(p)
                arrays["value"][a, b, c] = v
                se = r.stderr.get(p)
                arrays["stderr"][a, b, c] = math.nan if se is None else se
                arrays["ci_low"][a, b, c] = r.ci_low.get(p, math.nan)
                arrays["ci_high"][a, b, c] = r.ci_high.get(p, math.nan)
                kind[b, c] = "free" if p in r.free else "fixed"
            for p, v in r.derived.items():
                if p in r.params:
                    continue
                c = params.index(p)
                arrays["value"][a, b, c] = v
                arrays["stderr"][a, b, c] = r.derived_stderr.get(p, math.nan)
                kind[b, c] = "derived"
            for name in STAT_COLUMNS:
                stats[name][a, b] = getattr(r, name)
            n_total[a, b] = table["n_total"].iloc[i]
            for crit in CRITERIA:
                ranks[crit][a, b] = table[f"rank_{crit}"].iloc[i]
            success[a, b] = int(r.success)
            message[a, b] = r.message
        data = {
            "value": (("snapshot", "model", "param"), arrays["value"], {"long_name": "parameter value", "units": "1"}),
            "stderr": (("snapshot", "model", "param"), arrays["stderr"],
                       {"long_name": "standard error (inverse Hessian of -ln L; delta method for derived)",
                        "units": "1"}),
            "ci_low": (("snapshot", "model", "param"), arrays["ci_low"], {"long_name": "confidence interval, lower",
                                                                          "units": "1"}),
            "ci_high": (("snapshot", "model", "param"), arrays["ci_high"], {"long_name": "confidence interval, upper",
                                                                            "units": "1"}),
            "param_kind": (("model", "param"), kind.astype(str), {"long_name": "free, fixed or derived"}),
            "success": (("snapshot", "model"), success, {"long_name": "fit succeeded", "flag_values": "0 1",
                                                         "units": "1"}),
            "message": (("snapshot", "model"), message.astype(str), {"long_name": "fit message"}),
        }
        for name in STAT_COLUMNS:
            units, long_name = _STAT_ATTRS[name]
            data[name] = (("snapshot", "model"), stats[name], {"units": units, "long_name": long_name})
        units, long_name = _STAT_ATTRS["n_total"]
        data["n_total"] = (("snapshot", "model"), n_total, {"units": units, "long_name": long_name})
        for name, (units, long_name) in {"applied_load": ("N", "external load on the piston"),
                                         "timestep": ("1", "step counter of the source")}.items():
            if name in table:
                values = [table.loc[table["snapshot"] == s, name].iloc[0] for s in self.snapshots]
                data[name] = (("snapshot",), np.asarray(values), {"units": units, "long_name": long_name})
        for crit, direction in CRITERIA.items():
            data[f"rank_{crit}"] = (("snapshot", "model"), ranks[crit],
                                    {"units": "1", "long_name": f"rank by {crit} ({direction} is better; 1 = best)",
                                     "direction": direction})
        attrs = {k: (json.dumps(v) if isinstance(v, (dict, list)) else int(v) if isinstance(v, bool) else v)
                 for k, v in self.attrs.items() if v is not None}
        attrs.update(criteria=json.dumps(CRITERIA), formulas=FORMULAS)
        return xr.Dataset(data, coords={"snapshot": snapshots, "model": models, "param": params}, attrs=attrs)

    def to_netcdf(self, path: str | os.PathLike, *, inputs=()) -> None:
        """Write :meth:`to_xarray` to netCDF4 (numbers, not pickled objects), atomically."""
        write_netcdf(path, self.to_xarray(), inputs=inputs)

    # ------------------------------------------------------------------ text
    def format(self, criterion: str = "aic", *, wide: bool = False) -> str:
        """A plain-text table, sorted by ``criterion`` within each snapshot, with the criteria's directions.

        Parameters
        ----------
        criterion : str
            The criterion the models of a snapshot are ranked by (:data:`CRITERIA`).
        wide : bool
            One line per (snapshot, model) with every column (about 230 characters) instead of
            the default: a block per snapshot, one row per model, within 120 characters.
        """
        return report_text(self, criterion, wide=wide)

    def __repr__(self) -> str:
        return f"<FitReport: {len(self.snapshots)} snapshot(s) x {len(self.models)} model(s)>\n{self.format()}"

    def _repr_html_(self) -> str:
        """The report as HTML for Jupyter (xarray's pattern): a header with the provenance, then one
        collapsible table per snapshot, sorted by AIC, with the criteria's directions."""
        return report_html(self)

    # ------------------------------------------------------------------ figure
    def plot(self, snapshot: int | None = None, **kwargs):
        """P(f) with error bars, every fitted curve and residuals (see :func:`granstat.plot.plot_fit`)."""
        from granstat.plot import plot_fit

        return plot_fit(self, snapshot=snapshot, **kwargs)
