"""A newcomer's first hour (issue 28): fits that say what they left out, help that shows defaults and
examples, errors in the command line's words, a fit table within 120 columns."""

import os
import warnings

import numpy as np
import pytest

import granstat as gs
from helpers import TESTS
from granstat.cli import build_parser, main
from granstat.cli.words import EXAMPLES, cli_words
from granstat.fitting.report_text import TABLE_WIDTH

LAMMPS = os.path.join(TESTS, "data", "lammps")
CONTACTS = os.path.join(LAMMPS, "contacts.granular.dump.gz")
ATOMS = os.path.join(LAMMPS, "atoms.granular.dump.gz")


@pytest.fixture(scope="module")
def pack():
    return gs.load(CONTACTS, source="lammps", preset="lammps-granular", atoms=ATOMS)


@pytest.fixture(scope="module")
def pack_file(pack, tmp_path_factory):
    path = tmp_path_factory.mktemp("pack") / "pack.nc"
    gs.save(pack, path)
    return str(path)


# ---------------------------------------------------------------- 1. contacts left out are counted
def test_a_fit_that_leaves_contacts_out_says_how_many_it_kept(pack):
    total = pack.granstat.normal_forces(0).size
    with pytest.warns(gs.GranstatWarning, match=rf"snapshot 0: kept \d+ of {total} contacts \([\d.]+ %\): "
                                                r"left out rattlers with zmin = 2"):
        report = gs.fit(gs.network.backbone(pack, zmin=2), models="gaussian", snapshot=0)
    row = report.table.iloc[0]
    assert row["n_total"] == total and row["nobs"] < total
    assert list(report.table.columns).index("n_total") == list(report.table.columns).index("nobs") + 1
    assert f"of {total} forces fitted" in report.format()
    assert "left out: snapshot 0: kept" in report.format()
    assert "n_total" in report._repr_html_()
    assert report.to_xarray()["n_total"].values[0, 0] == total


def test_a_fit_that_keeps_everything_does_not_warn(pack):
    with warnings.catch_warnings():
        warnings.simplefilter("error", gs.GranstatWarning)
        report = gs.fit(pack, models="gaussian", snapshot=0)
    assert report.table["n_total"].iloc[0] == pack.granstat.normal_forces(0).size
    assert "left_out" not in report.attrs


def test_a_fit_with_fewer_contacts_than_its_models_bear_is_refused_naming_the_option(pack):
    with pytest.raises(gs.InputError, match=r"keeps \d+ of \d+ contacts, fewer than the 600 .*lower zmin"):
        gs.fit(gs.network.backbone(pack, zmin=2), models="gaussian", snapshot=0, min_forces=600)
    code = main(["fit", CONTACTS, "--option", "preset=lammps-granular", "--option", f"atoms={ATOMS}",
                 "--exclude-rattlers", "--zmin", "3", "--snapshot", "0"])
    assert code == 2


def test_cli_refusal_of_the_backbone_names_the_cli_options(pack_file, capsys):
    assert main(["fit", pack_file, "--exclude-rattlers", "--zmin", "3", "--snapshot", "0", "-q"]) == 2
    err = capsys.readouterr().err
    assert "--zmin" in err and "--exclude-rattlers" in err and "exclude_rattlers" not in err


# ---------------------------------------------------------------- 2. help that teaches
@pytest.mark.parametrize("command", sorted(EXAMPLES))
def test_every_command_help_shows_examples_that_name_it(command):
    text = build_parser().commands[command].format_help()
    assert "examples:" in text
    assert text.count(f"granstat {command}") >= 3  # the usage line and at least two examples


def test_help_shows_defaults():
    commands = build_parser().commands
    simulate = commands["simulate"].format_help()
    assert "(default: 1032)" in simulate and "(default: steel)" in simulate
    fit = " ".join(commands["fit"].format_help().split())
    for text in ("(default: 30)", "(default: all)", "(default: drop)", "(default: aic)", "(default: 0)"):
        assert text in fit
    plot = " ".join(commands["plot"].format_help().split())
    assert "(default: paper)" in plot and "cannot be told apart" in plot  # why plot's default differs
    assert "(default: 1.0)" in " ".join(commands["network"].format_help().split())


def test_errors_use_the_command_lines_words():
    parser = build_parser().commands["network"]
    assert cli_words("friction mobilization needs mu: pass mu= (or friction)", parser) == \
        "friction mobilization needs mu: use --mu (or friction)"
    assert cli_words("parameter 'zmin': bad; use exclude_rattlers", parser).startswith("--zmin: bad")
    fit = build_parser().commands["fit"]
    assert cli_words("parameter 'zmin': x; fit without exclude_rattlers", fit) == "--zmin: x; fit without --exclude-rattlers"
    assert cli_words("the cross-section is unknown: pass area=", fit) == "the cross-section is unknown: use --option area="
    plot = build_parser().commands["plot"]
    assert cli_words("parameter 'format': unknown", plot) == "--format: unknown"  # dest figure_format
    assert cli_words("parameter '--output': cannot write", plot) == "--output: cannot write"
    assert cli_words("x.csv: parameter 'path': empty", plot) == "x.csv: input: empty"


def test_typos_get_the_nearest_name(pack_file, capsys):
    assert main(["fit", pack_file, "--models", "gauss"]) == 2
    assert "did you mean 'gaussian'?" in capsys.readouterr().err
    assert main(["fit", pack_file, "--format", "tabel"]) == 2
    assert "did you mean 'table'?" in capsys.readouterr().err
    assert main(["fti", pack_file]) == 2
    assert "did you mean 'fit'?" in capsys.readouterr().err
    assert main(["describe", CONTACTS, "--option", "preset=lammps-granuler"]) == 2
    assert main(["describe", CONTACTS, "--option", "atom=x"]) == 2
    assert "did you mean 'atoms'?" in capsys.readouterr().err


def test_option_on_a_dataset_says_options_apply_to_sources(pack_file, capsys):
    assert main(["network", pack_file, "--option", "mu=0.3"]) == 2
    err = capsys.readouterr().err
    assert "options apply to sources" in err and "use --mu 0.3" in err
    assert main(["describe", pack_file, "--option", "preset=x"]) == 2
    assert "leave out --option" in capsys.readouterr().err


def test_an_atom_dump_as_the_contacts_file_is_named(capsys):
    assert main(["describe", ATOMS]) == 2
    err = capsys.readouterr().err
    assert "this is a 'dump custom' atom file" in err and f"--option atoms={ATOMS}" in err


def test_network_takes_mu_and_the_network_options(pack_file, capsys):
    assert main(["network", pack_file, "--mu", "0.5", "--threshold", "2", "--format", "csv"]) == 0
    loose = capsys.readouterr().out
    assert main(["network", pack_file, "--mu", "0.05", "--threshold", "2", "--format", "csv"]) == 0
    assert capsys.readouterr().out != loose  # mu changes the mobilization


def test_one_snapshot_is_singular(pack, tmp_path, capsys):
    one = gs.dataset.from_snapshots([{k: pack[k].values[pack.granstat.contact_slice(0)]
                                      for k in ("normal_force",)}], source="test")
    gs.save(one, tmp_path / "one.nc")
    assert main(["convert", str(tmp_path / "one.nc"), "-o", str(tmp_path / "two.nc")]) == 0
    assert "1 snapshot," in capsys.readouterr().out


# ---------------------------------------------------------------- 3. a fit table a person can read
def test_the_default_table_fits_120_columns_and_wide_keeps_every_column(pack):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = gs.fit(pack, models="q,mueth,stretched-exponential,neutral-fractional", snapshot=[0, 1], bootstrap=2)
    text = report.format()
    assert max(len(line) for line in text.splitlines()) <= TABLE_WIDTH
    assert "pKS" in text and "pAD" in text  # bootstrap p-values in the table view
    assert text.count("\nrank  model") == 2  # a block per snapshot
    wide = report.format(wide=True)
    assert max(len(line) for line in wide.splitlines()) > TABLE_WIDTH
    assert "n_total" in wide.splitlines()[0] and "pKS" in wide.splitlines()[0]


def test_parameters_at_a_bound_are_flagged_and_mean_inf_explained():
    rng = np.random.default_rng(3)
    narrow = gs.fit(1 + 0.01 * rng.standard_normal(500), models="q")  # k runs to its upper bound
    assert narrow.results[0].info["at_bound"] == ["k"]
    text = " ".join(narrow.format().split())
    assert "k=500 (at bound)" in text and "(at bound): the optimum lies on the parameter's bound" in text
    f = np.abs(rng.standard_cauchy(1000))
    heavy = gs.fit(f / f.mean(), models="neutral-fractional")  # a folded-Cauchy tail: alpha <= 1
    assert np.isinf(heavy.table["mean"].iloc[0])
    text = " ".join(heavy.format().split())
    assert "mean=inf" in text and "mean=inf: the fitted law's power-law tail" in text
    assert "mean=inf: the fitted law" in heavy._repr_html_()


def test_the_table_has_load_and_timestep(tmp_path):
    ds = gs.dataset.from_snapshots(
        [{"normal_force": np.random.default_rng(k).exponential(1.0, 300), "applied_load": load, "timestep": step}
         for k, (load, step) in enumerate([(0.0, 100), (490.0, 200)])], source="test")
    report = gs.fit(ds, models="exponential")
    assert list(report.table["applied_load"]) == [0.0, 490.0]
    assert list(report.table["timestep"]) == [100, 200]
    assert "snapshot 1 (load 490 N, timestep 200)" in report.format()
    assert "load 490 N" in report._repr_html_()


# ---------------------------------------------------------------- 4. progress by default in a terminal
class _Terminal:
    def isatty(self):
        return True

    def write(self, text):
        return len(text)

    def flush(self):
        pass


def test_progress_shows_on_a_terminal_only_outside_ci(monkeypatch):
    from granstat.cli.arguments import progress_wanted

    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("TERM", raising=False)
    monkeypatch.setattr("sys.stderr", _Terminal())
    assert progress_wanted()
    monkeypatch.setenv("CI", "true")
    assert not progress_wanted()
    monkeypatch.delenv("CI")
    monkeypatch.setattr("sys.stderr", open(os.devnull, "w"))  # piped / redirected
    assert not progress_wanted()


def test_the_fit_bar_counts_every_fit_and_bootstrap_refit(pack, capsys):
    gs.fit(pack, models="q,exponential", snapshot=[0, 1], bootstrap=2, progress=True)
    err = capsys.readouterr().err
    assert "12/12" in err and "fit snapshot 1: exponential" in err  # 2 snapshots x 2 models x (1 + 2)


def test_the_dem_bar_shows_the_load_steps_and_the_static_criterion(capsys):
    gs.open_source("dem", particles=40, width_diameters=6, loads=[0, 50], seed=1, progress=True).read()
    err = capsys.readouterr().err
    assert "3/3" in err and "load 50 N" in err  # settling and two loads, not the step limit
    assert "imbalance" in err and "static below 0.0001" in err
