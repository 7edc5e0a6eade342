"""granstat.testing: check_source on every built-in source, check_model on the models, and checks that can fail."""

import os

import numpy as np
import pytest

import granstat as gs
from granstat import ForceSource, InputError
from granstat.models import ForceModel
from granstat.testing import check_model, check_source, model_checks, source_checks
from helpers import needs_jit

DATA = str(gs.data.data_dir())
LAMMPS = os.path.join(DATA, "lammps")
PAIR_LOCAL = "dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12"


def test_check_source_passes_on_the_csv_source():
    check_source("csv", os.path.join(DATA, "synthetic_forces.csv"))


def test_check_source_passes_on_the_lammps_source():
    check_source("lammps", os.path.join(LAMMPS, "contacts.granular.dump.gz"), pair_local=PAIR_LOCAL,
                 atoms=os.path.join(LAMMPS, "atoms.granular.dump.gz"))


@needs_jit
def test_check_source_passes_on_the_dem_source_and_its_steps():
    check_source("dem", None, material="steel", loads=[0, 200], particles=60, width_diameters=10)


def test_the_source_checks_are_named_for_parametrize():
    names = [name for name, _ in source_checks("csv", os.path.join(DATA, "synthetic_forces.csv"))]
    assert "check_dataset" in names and "check_empty_and_truncated_file" in names and "check_steps" in names


class Lenient(ForceSource):
    """Reads any file as one force per line, accepting what it should refuse.

    Options
    -------
    scale : float
        Multiplies the forces.
    """

    name = "lenient"
    description = "a source that lets bad input through"
    file_extensions = (".forces",)

    def __init__(self, path=None, *, scale: float = 1.0):
        super().__init__(path, scale=scale)

    def _read(self):
        forces = []
        try:
            with open(self.path) as handle:
                for line in handle:
                    try:
                        forces.append(float(line))
                    except ValueError:
                        pass  # a bad line silently skipped: what check_source must catch
        except FileNotFoundError:
            pass
        return gs.from_snapshots([{"normal_force": np.array(forces or [1.0]) * self.options["scale"]}],
                                 source=self.name, source_options=self.options, check=False)


def test_check_source_catches_a_source_that_accepts_bad_input(tmp_path):
    sample = tmp_path / "run.forces"
    sample.write_text("1.0\n2.0\n3.5\n" * 20)
    with pytest.raises(AssertionError, match="check_missing_file: a missing file: accepted"):
        check_source(Lenient, str(sample))


class MarkBlind(ForceSource):
    """Claims to read a byte-order mark, and reads it as part of the first number.

    Options
    -------
    scale : float
        Multiplies the forces.
    """

    name = "mark-blind"
    description = "a source that says it reads a byte-order mark and does not"
    byte_order_mark = True

    def __init__(self, path=None, *, scale: float = 1.0):
        super().__init__(path, scale=scale)

    def _read(self):
        with gs.sources.reading(self.path) as where, open(self.path, encoding="utf-8") as handle:
            forces = []
            for where.line, line in enumerate(handle, start=1):
                try:
                    forces.append(float(line))
                except ValueError:
                    raise InputError(f"not a number: {line!r}", file=self.path, line=where.line) from None
        if not forces:
            raise InputError("no forces", file=self.path)
        return gs.from_snapshots([{"normal_force": np.array(forces) * self.options["scale"]}],
                                 source=self.name, source_options=self.options, check=False)


def test_check_source_catches_a_source_that_misreads_a_byte_order_mark(tmp_path):
    sample = tmp_path / "run.txt"
    sample.write_text("1.0\n2.0\n3.5\n" * 20)
    check = dict(source_checks(MarkBlind, str(sample)))["check_byte_order_mark"]
    with pytest.raises(AssertionError, match=r"declares byte_order_mark, and refuses .*not a number: '\\ufeff1\.0"):
        check()
    MarkBlind.byte_order_mark = False  # then the base refuses the file, naming it, before _read
    try:
        check()
        with pytest.raises(InputError, match=r"run.txt:1: the file starts with a UTF-8 byte-order mark"):
            sample.write_bytes(b"\xef\xbb\xbf" + sample.read_bytes())
            MarkBlind(str(sample)).read()
    finally:
        MarkBlind.byte_order_mark = True


class Undocumented(ForceSource):
    """A source whose option is not described."""

    name = "undocumented"
    description = "an option without a word"

    def __init__(self, path=None, *, secret: int = 1):
        super().__init__(path, secret=secret)


def test_check_source_wants_every_option_described():
    with pytest.raises(AssertionError, match="check_declarations: option 'secret' is not described"):
        check_source(Undocumented, "x.txt")


@pytest.mark.parametrize("name", ["gaussian", "q", "mueth", "exponential", "stretched-exponential"])
def test_check_model_passes_on_the_closed_form_models(name):
    check_model(name)


def test_check_model_passes_on_a_fractional_model():
    check_model("neutral-fractional")


def test_check_model_catches_a_density_that_is_not_normalized():
    class Twice(ForceModel):
        name = "twice"
        description = "twice the exponential"
        equation = "P(f) = 2 exp(-f)"
        parameters = ("scale",)
        bounds = {"scale": (0.1, 10.0)}
        defaults = {"scale": 1.0}
        density = staticmethod(lambda f, scale=1.0: 2.0 * np.exp(-np.asarray(f) / scale) / scale)

    assert [name for name, _ in model_checks(Twice)][0] == "check_model_declarations"
    with pytest.raises(AssertionError, match="integrates to 2"):
        check_model(Twice)


def test_unknown_names_are_input_errors():
    with pytest.raises(InputError, match="unknown source"):
        check_source("no-such-source", "x")
