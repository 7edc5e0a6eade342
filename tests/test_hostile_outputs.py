"""Outputs that are not regular files: devices, named pipes, sockets and links to them are refused by every
writer, before any work, and never replaced; ``-o -`` streams to the standard output."""

from __future__ import annotations

import os
import socket
import stat

import numpy as np
import pytest

import granstat as gs
from granstat._output import atomic_output, check_output, special_file_kind
from granstat.cli import main
from granstat.errors import InputError


def write_csv(path, n=300, seed=0):
    rng = np.random.default_rng(seed)
    path.write_text("F\n" + "\n".join(f"{x:.6f}" for x in rng.gamma(2.0, 0.5, n)) + "\n")
    return path


def _device(tmp_path, name="devnull"):
    path = tmp_path / name
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the numbers of /dev/null
    except (PermissionError, OSError):
        pytest.skip("mknod needs root")
    return path


def _fifo(tmp_path, name="pipe"):
    path = tmp_path / name
    os.mkfifo(path)
    return path


def _socket(tmp_path, name="sock"):
    path = tmp_path / name
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(path))
    server.close()
    return path


def _link_to_device(tmp_path, name="link.nc"):
    device = _device(tmp_path, "dev-target")
    link = tmp_path / name
    link.symlink_to(device)
    return link


SPECIALS = {"device": _device, "fifo": _fifo, "socket": _socket, "link": _link_to_device}


def _unchanged(path, before):
    after = os.lstat(path)
    return (stat.S_IFMT(after.st_mode), after.st_ino) == before


def _identity(path):
    info = os.lstat(path)
    return stat.S_IFMT(info.st_mode), info.st_ino


@pytest.mark.parametrize("kind", sorted(SPECIALS))
def test_the_helper_refuses_every_kind_of_non_regular_file(tmp_path, kind):
    path = SPECIALS[kind](tmp_path)
    before = _identity(path)
    assert special_file_kind(path) is not None
    with pytest.raises(InputError, match="not a regular file") as caught:
        check_output(path)
    assert str(path) in str(caught.value)
    with pytest.raises(InputError, match="not a regular file"):
        with atomic_output(path) as tmp:
            open(tmp, "w").write("x")
    assert _unchanged(path, before)
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".granstat-")]


def test_a_device_appearing_while_writing_is_not_replaced(tmp_path):
    target = tmp_path / "out.csv"
    with pytest.raises(InputError, match="character device"):
        with atomic_output(target) as tmp:
            open(tmp, "w").write("x")
            _device(tmp_path, "out.csv")
    assert stat.S_ISCHR(os.lstat(target).st_mode)


@pytest.mark.parametrize("kind", sorted(SPECIALS))
@pytest.mark.parametrize("command", ["fit", "plot", "convert"])
def test_every_command_refuses_a_non_regular_output_before_work(tmp_path, capsys, kind, command):
    data = write_csv(tmp_path / "forces.csv")
    out = SPECIALS[kind](tmp_path)
    before = _identity(out)
    argv = {"fit": ["fit", str(data), "--models", "exponential", "-o", str(out)],
            "plot": ["plot", str(data), "--models", "exponential", "-o", str(out), "--format", "png"],
            "convert": ["convert", str(data), "-o", str(out)]}[command]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "not a regular file" in err and str(out) in err and "Traceback" not in err
    assert _unchanged(out, before)


@pytest.mark.parametrize("writer", ["save", "to_csv", "to_netcdf", "save_figure"])
def test_every_python_writer_refuses_a_device(tmp_path, writer):
    data = write_csv(tmp_path / "forces.csv")
    out = _device(tmp_path)
    ds = gs.load(data)
    if writer == "save":
        call = lambda: gs.save(ds, out)  # noqa: E731
    else:
        report = gs.fit(ds, models=["exponential"])
        if writer == "save_figure":
            from granstat.plot import save_figure
            call = lambda: save_figure(report.plot(), out, "png")  # noqa: E731
        else:
            call = lambda: getattr(report, writer)(out)  # noqa: E731
    with pytest.raises(InputError, match="character device"):
        call()
    assert stat.S_ISCHR(os.lstat(out).st_mode)


def test_dash_streams_to_stdout(tmp_path, capfdbinary, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = write_csv(tmp_path / "forces.csv")
    assert main(["fit", str(data), "--models", "exponential", "-o", "-"]) == 0
    out = capfdbinary.readouterr().out
    assert out.splitlines()[0].startswith(b"snapshot,") or b",model," in out.splitlines()[0], out[:200]
    assert main(["plot", str(data), "--models", "exponential", "-o", "-", "--format", "png"]) == 0
    captured = capfdbinary.readouterr()
    assert captured.out.startswith(b"\x89PNG") and b"wrote the standard output" in captured.err
    assert main(["convert", str(data), "-o", "-"]) == 0
    out = capfdbinary.readouterr().out
    assert out[:4] == b"\x89HDF"  # netCDF4
    assert not os.path.exists(tmp_path / "-")
    nc = tmp_path / "copy.nc"
    nc.write_bytes(out)
    assert gs.load_dataset(nc).sizes["contact"] == 300


def test_dash_without_a_format_is_refused_for_a_figure(tmp_path, capsys):
    data = write_csv(tmp_path / "forces.csv")
    assert main(["plot", str(data), "-o", "-"]) == 2
    assert "needs a format" in capsys.readouterr().err
