"""
The paper in short: steel at 0 N and 2000 N
===========================================

A small version of the reproduction of Vargas et al., Phys. Rev. E 68,
021302 (2003): one small steel pack, simulated under gravity alone and with
the largest load of the paper (2000 N on the piston), and the comparison of
its Fig. 4: the fractional models against the q-model and Mueth's forms, at
the largest load. The fits are maximum likelihood on the raw forces, ranked by
AIC and BIC, next to the paper's own curves (drawn by eye, with D = z = 1).

This pack has 300 spheres, not the paper's 1032, and one seed, not an
ensemble: the numbers below carry the noise of ~550 contacts. The full
reproduction (Figs. 2-4, steel and elastomer, eight seeds each) is one scene
file, ``docs/examples/scenes/paper.toml``, run with
``granstat run docs/examples/scenes/paper.toml`` (see :doc:`/scenes`); its
results, with the discussion of where they agree with the paper and why
they differ, are the paper-reproduction page (``docs/paper.md``).
"""

import granstat as gs

# %%
# The full study, for reference: ``docs/examples/scenes/paper.toml``
#
# .. literalinclude:: /examples/scenes/paper.toml
#    :language: toml

# %%
# Simulate
# --------
# The steel preset of Table I (diameter 1 cm, friction 0.29), 300 spheres in
# a box 15 diameters wide; one snapshot at 0 N and one at 2000 N.
ds = gs.open_source("dem", material="steel", loads=[0, 2000], particles=300, width_diameters=15, seed=1).read()
for row in ds.granstat.describe()["per_snapshot"]:
    print(f"{row['applied_load']:6g} N: {row['contacts']} contacts ({row['wall_contacts']} with walls), "
          f"mean force {row['mean_force']:.3g} N, max relative overlap "
          f"{100 * float(ds['max_relative_overlap'][row['snapshot']]):.2f} %")

# %%
# Fit
# ---
# The paper's models, plus the q-model with its k held at the paper's 3
# (``q-k3``, no free parameter).
models = ["gaussian", "time-fractional", "neutral-fractional", "q", "q-k3", "mueth", "mueth-generalized"]
report = gs.fit(ds, models=models, method="mle")
print(report.format())

# %%
# Fitted orders against the paper's
# ---------------------------------
# The paper reports a Gaussian (alpha = 2, beta = 1) at 0 N and the neutral
# solution with alpha = beta = 1.7 at 2000 N (Figs. 2a, 2c, 4b), by eye and
# without errors. Here: each model's AIC and BIC difference to the best model
# of its snapshot (0 = best; differences above ~10 are decisive), and the
# maximum-likelihood orders with their standard errors ("-": the order is
# fixed by the model, or the fit ended on a bound, where no error is given).
paper = {0.0: "Gaussian: alpha = 2, beta = 1", 2000.0: "neutral: alpha = beta = 1.7"}
table = report.table.copy()
table.insert(0, "load_N", ds["applied_load"].values[table["snapshot"].to_numpy()])
for criterion in ("aic", "bic"):
    table[f"d{criterion.upper()}"] = table[criterion] - table.groupby("snapshot")[criterion].transform("min")
print(table[["load_N", "model", "nvarys", "dAIC", "dBIC", "ks_stat"]].sort_values(["load_N", "dAIC"])
      .to_string(index=False, float_format="%.3g"))
fractional = table[table["model"].isin(["gaussian", "time-fractional", "neutral-fractional"])]
for load, rows in fractional.groupby("load_N"):
    print(f"\n{load:g} N, the paper: {paper[load]}")
    print(rows[["model", "alpha", "alpha_stderr", "beta", "beta_stderr", "dAIC"]]
          .to_string(index=False, float_format="%.3g", na_rep="-"))

# %%
# Fig. 4 at the largest load
# --------------------------
# The neutral-fractional, q (k = 3) and generalized Mueth fits at 2000 N, with
# the paper's curves for steel at 2000 N as pale bands of the model's colour (neutral alpha = beta = 1.7,
# D = z = 1; generalized Mueth a = 2.2, b = 0.98, c = 1.1, d = 1.8). The
# paper's fractional curve is the symmetric density on f >= 0, so it
# integrates to 1/2 there: it sits below a normalized P(f) by a factor of 2.
fig = report.plot(snapshot=1, models=["neutral-fractional", "q-k3", "mueth-generalized"],
                  paper_curves=[("neutral-fractional", {"alpha": 1.7, "D": 1.0, "z": 1.0}),
                                ("mueth-generalized", {"a": 2.2, "b": 0.98, "c": 1.1, "d": 1.8})])

# %%
# and the gravity-only pack against the paper's Gaussian (Fig. 2a):
fig0 = report.plot(snapshot=0, models=["gaussian", "time-fractional", "neutral-fractional"],
                   paper_curves=[("gaussian", {"D": 1.0, "z": 1.0})])
