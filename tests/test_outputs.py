"""Outputs never lose data: one atomic helper, outputs that are inputs refused, full disks, read-only folders."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest

import granstat as gs
from granstat._output import atomic_output, check_output
from granstat.cli import main
from granstat.errors import InputError, OutputError


def write_csv(path, n=200, seed=0):
    rng = np.random.default_rng(seed)
    path.write_text("F\n" + "\n".join(f"{x:.6f}" for x in rng.gamma(2.0, 0.5, n)) + "\n")
    return path


def temporaries(folder):
    return [p for p in os.listdir(folder) if p.startswith(".granstat-")]


def one_error_line(stderr, command):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"granstat {command}: error:") and "Traceback" not in stderr
    return lines[0]


# -- the helper ---------------------------------------------------------------------------------------


def test_atomic_output_replaces_only_when_complete(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(ZeroDivisionError):
        with atomic_output(target) as tmp:
            with open(tmp, "w") as handle:
                handle.write("half")
            1 / 0
    assert target.read_text() == "old" and not temporaries(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(target) as tmp:
            open(tmp, "w").write("half")
            raise KeyboardInterrupt
    assert target.read_text() == "old" and not temporaries(tmp_path)
    with atomic_output(target) as tmp:
        assert os.path.dirname(tmp) == str(tmp_path) and tmp.endswith(".txt")
        open(tmp, "w").write("new")
    assert target.read_text() == "new" and not temporaries(tmp_path)


def test_new_outputs_get_the_umask_permissions_and_replaced_ones_keep_theirs(tmp_path):
    old = os.umask(0o022)
    try:
        with atomic_output(tmp_path / "new.txt") as tmp:
            open(tmp, "w").write("x")
        assert os.stat(tmp_path / "new.txt").st_mode & 0o777 == 0o644
        os.chmod(tmp_path / "new.txt", 0o640)
        with atomic_output(tmp_path / "new.txt") as tmp:
            open(tmp, "w").write("y")
        assert os.stat(tmp_path / "new.txt").st_mode & 0o777 == 0o640
    finally:
        os.umask(old)


def test_bad_output_paths_are_refused_with_the_path(tmp_path):
    with pytest.raises(InputError, match="empty"):
        check_output("")
    with pytest.raises(InputError, match="is a folder") as error:
        check_output(tmp_path)
    assert error.value.file == str(tmp_path)
    with pytest.raises(InputError, match="folder does not exist") as error:
        check_output(tmp_path / "missing" / "out.nc")
    assert error.value.file == str(tmp_path / "missing")
    (tmp_path / "afile").write_text("")
    with pytest.raises(InputError, match="is a file"):
        check_output(tmp_path / "afile" / "out.nc")


def test_an_output_through_a_link_replaces_the_linked_file(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    with atomic_output(link) as tmp:
        open(tmp, "w").write("new")
    assert link.is_symlink() and real.read_text() == "new"


# -- outputs that are inputs ----------------------------------------------------------------------------


def test_convert_onto_its_input_is_refused_and_the_input_is_intact(tmp_path, capsys):
    source = write_csv(tmp_path / "in.csv")
    before = source.read_bytes()
    assert main(["convert", str(source), "-o", str(source)]) == 2
    line = one_error_line(capsys.readouterr().err, "convert")
    assert "in.csv" in line and "input" in line
    link = tmp_path / "alias.nc"
    link.symlink_to(source)
    assert main(["convert", str(source), "-o", str(link)]) == 2
    assert "input" in one_error_line(capsys.readouterr().err, "convert")
    assert main(["fit", str(source), "--models", "gaussian", "-o", str(source)]) == 2
    one_error_line(capsys.readouterr().err, "fit")
    assert main(["plot", str(source), "--models", "gaussian", "-o", str(source)]) == 2
    one_error_line(capsys.readouterr().err, "plot")
    assert source.read_bytes() == before and not temporaries(tmp_path)


def test_save_refuses_to_overwrite_the_file_a_dataset_was_opened_from(tmp_path):
    ds = gs.load(write_csv(tmp_path / "in.csv"))
    gs.save(ds, tmp_path / "a.nc")
    before = (tmp_path / "a.nc").read_bytes()
    import xarray as xr

    with xr.open_dataset(tmp_path / "a.nc", engine="netcdf4", chunks={}) as lazy:  # still reading from a.nc
        with pytest.raises(InputError, match="input"):
            gs.save(lazy, tmp_path / "a.nc")
    loaded = gs.load_dataset(tmp_path / "a.nc")  # in memory, the file closed: writing it back is safe and allowed
    gs.save(loaded, tmp_path / "a.nc")
    before = (tmp_path / "a.nc").read_bytes()
    with pytest.raises(InputError, match="input"):
        gs.save(ds, tmp_path / "in.csv")  # the CSV it was read from
    assert (tmp_path / "a.nc").read_bytes() == before


def test_option_files_count_as_inputs(tmp_path, capsys):
    source = write_csv(tmp_path / "in.csv")
    other = tmp_path / "calibration.csv"
    other.write_text("a,b\n1,2\n")
    before = other.read_bytes()
    assert main(["convert", str(source), "--option", f"calibration={other}", "-o", str(other)]) == 2
    assert "input" in one_error_line(capsys.readouterr().err, "convert")
    assert other.read_bytes() == before


@pytest.mark.parametrize("output, words", [
    ("", "empty"), ("{tmp}", "folder"), ("{tmp}/missing/o.nc", "does not exist"),
])
def test_cli_bad_output_paths_one_line_exit_2(tmp_path, capsys, output, words):
    source = write_csv(tmp_path / "in.csv")
    assert main(["convert", str(source), "-o", output.format(tmp=tmp_path)]) == 2
    assert words in one_error_line(capsys.readouterr().err, "convert")


def test_plot_with_an_unknown_figure_format_is_refused_before_any_fit(tmp_path, capsys):
    source = write_csv(tmp_path / "in.csv")
    assert main(["plot", str(source), "-o", str(tmp_path / "fig.xyz")]) == 2
    assert "unknown figure format" in one_error_line(capsys.readouterr().err, "plot")
    assert not (tmp_path / "fig.xyz").exists()


def test_plot_keeps_the_format_of_the_final_suffix(tmp_path, capsys):
    source = write_csv(tmp_path / "in.csv")
    assert main(["plot", str(source), "--models", "gaussian", "-o", str(tmp_path / "fig.pdf")]) == 0
    assert (tmp_path / "fig.pdf").read_bytes().startswith(b"%PDF") and not temporaries(tmp_path)


# -- a full disk ------------------------------------------------------------------------------------------


def _limited(limit):
    def preexec():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


@pytest.mark.parametrize("command, name, limit", [
    (["convert"], "out.nc", 8192),
    (["fit", "--models", "gaussian"], "table.nc", 8192),
    (["fit", "--models", "gaussian"], "table.csv", 256),  # the table is small: a smaller disk
    (["plot", "--models", "gaussian"], "fig.png", 8192),
])
def test_a_full_disk_leaves_the_old_output_intact_and_no_temporary(tmp_path, command, name, limit):
    source = write_csv(tmp_path / "in.csv", n=20000)
    target = tmp_path / name
    target.write_bytes(b"the old file")
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run([sys.executable, "-m", "granstat.cli", command[0], str(source), *command[1:],
                             "-o", str(target)], capture_output=True, text=True, env=env,
                            preexec_fn=_limited(limit), timeout=600)
    assert result.returncode == 1, result.stderr
    line = one_error_line(result.stderr, command[0])
    assert name in line
    assert target.read_bytes() == b"the old file"
    assert not temporaries(tmp_path)


def test_disk_failure_is_an_output_error_naming_the_path(tmp_path):
    target = tmp_path / "out.bin"
    with pytest.raises(OutputError) as error:
        with atomic_output(target) as tmp:
            raise OSError(28, "No space left on device")
    assert str(target) in str(error.value) and not temporaries(tmp_path) and not target.exists()


# -- a read-only folder ---------------------------------------------------------------------------------


def _unprivileged():
    """A command prefix that runs without the capabilities that let root ignore permissions."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root and setpriv (util-linux) is missing: cannot drop CAP_DAC_OVERRIDE")
    probe = subprocess.run([setpriv, "--inh-caps=-all", "--bounding-set=-all", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"running as root and setpriv cannot drop capabilities here: {probe.stderr.decode().strip()}")
    return [setpriv, "--inh-caps=-all", "--bounding-set=-all"]


def test_a_read_only_folder_is_one_line_and_leaves_nothing(tmp_path):
    prefix = _unprivileged()
    source = write_csv(tmp_path / "in.csv")
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "out.nc").write_bytes(b"the old file")
    folder.chmod(0o555)
    try:
        result = subprocess.run([*prefix, sys.executable, "-m", "granstat.cli", "convert", str(source), "-o",
                                 str(folder / "out.nc")], capture_output=True, text=True, timeout=300)
    finally:
        folder.chmod(0o755)
    assert result.returncode == 1, result.stderr  # an environment failure (docs/errors.md)
    line = one_error_line(result.stderr, "convert")
    assert "permission denied" in line and str(folder) in line
    assert (folder / "out.nc").read_bytes() == b"the old file" and not temporaries(folder)


# -- the command line's own errors ----------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["fit"], ["fit", "x.csv", "--bins", "2e9"], ["nonsense"],
                                  ["fit", "x.csv", "--method", "nope"]])
def test_argparse_errors_are_one_line_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "error:" in err and "usage:" not in err


def test_help_keeps_the_usage(capsys):
    assert main(["fit", "--help"]) == 0
    assert "usage:" in capsys.readouterr().out


def test_report_to_csv_still_writes_to_an_open_stream():
    import io

    report = gs.fit(np.random.default_rng(0).gamma(2.0, 0.5, 200), models="gaussian")
    buffer = io.StringIO()
    report.to_csv(buffer)
    assert buffer.getvalue().startswith("snapshot,model")


def test_write_netcdf_is_the_one_locked_atomic_netcdf_writer(tmp_path, monkeypatch):
    import xarray as xr

    from granstat.dataset import NETCDF_LOCK, write_netcdf

    path = tmp_path / "deep" / "fields.nc"
    grid = xr.Dataset({"pressure": ("x", np.arange(3.0))})
    profile = xr.Dataset({"depth": ("z", np.arange(2.0))})
    write_netcdf(path, grid, groups={"depth_profile": profile}, makedirs=True)
    assert xr.load_dataset(path)["pressure"].values.tolist() == [0.0, 1.0, 2.0]
    assert xr.load_dataset(path, group="depth_profile")["depth"].values.tolist() == [0.0, 1.0]
    held = []
    original = xr.Dataset.to_netcdf

    def spy(self, *args, **kwargs):
        held.append(NETCDF_LOCK._is_owned())
        if kwargs.get("group") == "broken":
            raise RuntimeError("disk gone")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(xr.Dataset, "to_netcdf", spy)
    with pytest.raises(RuntimeError, match="disk gone"):
        write_netcdf(path, grid * 2, groups={"broken": profile})
    assert held == [True, True]  # every write under the lock
    monkeypatch.undo()
    assert xr.load_dataset(path)["pressure"].values.tolist() == [0.0, 1.0, 2.0]  # the old file intact
    assert sorted(p.name for p in path.parent.iterdir()) == ["fields.nc"]  # no temporary left
