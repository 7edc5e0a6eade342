"""Checks a plugin runs on itself: :func:`check_source` for a source, :func:`check_model` for a model.

After scikit-learn's ``utils/estimator_checks.py``: each check is a small
function with a name that says what it checks; :func:`source_checks` and
:func:`model_checks` yield them (for ``pytest.mark.parametrize``), and
:func:`check_source` / :func:`check_model` run them all and raise an
:class:`AssertionError` naming the check that failed and why.  A third party
puts one line in its tests::

    from granstat.testing import check_source
    def test_my_source():
        check_source(MySource, "tests/data/sample.ext")

What :func:`check_source` checks:

* the **declarations** (:class:`granstat.ForceSource`'s contract): ``name``,
  ``description``, ``file_extensions``; every keyword option of ``__init__`` has
  a default, a resolvable type and is named in the class docstring;
  ``option_help`` names options and gives each a line of help; ``file_options``,
  ``option_keywords``, ``list_options`` and ``steps_option`` name options (a
  list option's default is a list or None);
* the **dataset** ``read()`` returns: it passes :func:`granstat.validate`;
  every variable has ``units`` and ``long_name``; the CF contiguous ragged
  layout (``contact_count`` sums to the contacts, ``sample_dimension``,
  ``snapshot_index`` in order); ``particle_i`` is a particle with a positive id
  (the network reads ids <= 0 as walls) and walls are the negative ids of
  :data:`granstat.dataset.WALL_IDS`; it saves to netCDF and
  loads back equal;
* the **provenance**: ``source`` is the source's name, ``source_options`` the
  JSON of the options and the path, ``granstat_version``, ``created``,
  ``history``, ``Conventions``; reading twice gives the same contacts;
* the **detection**: ``guess_can_open`` accepts the sample (when its
  extension is declared) and answers, without raising, for a missing file;
* the **refusals**: an unknown option, a missing file, an empty file and a
  truncated copy of the sample (cut in the middle of a line, its companions
  copied beside it) are :class:`granstat.InputError` naming the option or
  the file; a file option given a missing file is refused naming that file;
  a copy of the sample that starts with a UTF-8 byte-order mark reads the
  same where the source declares ``byte_order_mark``, else is refused naming
  the file;
* for a source that runs step by step (``steps_option``): ``iter_steps()``
  yields one snapshot per step, the same as ``read()``, each recording its
  ``platform``, and resumes from the state it yields;
* for a source with a ``chunks`` option: ``chunks="snapshot"`` gives a
  dataset equal to the eager one, dask-backed for a series of snapshots.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import shutil
import tempfile
import typing
from collections.abc import Callable, Iterator

import numpy as np

from granstat import models
from granstat.dataset import WALL_IDS, contact_slice, load_dataset, save, to_jsonable, validate
from granstat.errors import InputError
from granstat.sources import ForceSource, get_source, open_source

__all__ = ["check_source", "check_model", "source_checks", "model_checks"]

PROVENANCE = ("source", "source_options", "granstat_version", "created", "history", "Conventions")


def _source_class(cls):

    if isinstance(cls, str) or isinstance(cls, ForceSource):
        return get_source(cls)
    return cls


def _open(cls, path, options):

    return open_source(cls, path, **options) if cls.requires_path else open_source(cls, **options)


def _input_error(call: Callable, what: str):

    try:
        call()
    except InputError as error:
        return error
    except Exception as error:  # noqa: BLE001 - the check reports what else came out
        raise AssertionError(f"{what}: raised {type(error).__name__} ({error}), not granstat.InputError") from error
    raise AssertionError(f"{what}: accepted, not refused with granstat.InputError")


# ----------------------------------------------------------------------------------------- declarations
def check_declarations(cls, sample_path=None, options=None) -> None:
    """The class attributes of the contract, and every keyword option documented, typed and defaulted."""
    assert isinstance(cls.name, str) and cls.name, "name is a non-empty string"
    assert isinstance(cls.description, str) and cls.description, "description is one line of words"
    assert isinstance(cls.file_extensions, tuple) and all(
        isinstance(e, str) and e.startswith(".") for e in cls.file_extensions), "file_extensions: ('.ext', ...)"
    assert isinstance(cls.requires, tuple), "requires is a tuple of module names"
    names = cls.option_names()
    signature = inspect.signature(cls.__init__)
    doc = inspect.getdoc(cls) or ""
    for name in names:
        parameter = signature.parameters[name]
        assert parameter.default is not parameter.empty, f"option {name!r} has no default"
        assert name in doc, f"option {name!r} is not described in the class docstring"
    try:
        typing.get_type_hints(cls.__init__)
    except Exception as error:  # noqa: BLE001
        raise AssertionError(f"the annotations of __init__ cannot be resolved ({error})") from error
    for name, text in cls.option_help.items():
        assert name in names, f"option_help names {name!r}, which __init__ does not take"
        assert isinstance(text, str) and text.strip(), f"option_help[{name!r}] is a line of help"
    for attribute in ("file_options", "list_options"):
        value = getattr(cls, attribute)
        assert isinstance(value, tuple), f"{attribute} is a tuple of option names"
        assert set(value) <= set(names), f"{attribute} names options __init__ does not take"
    for name, keywords in cls.option_keywords.items():
        assert name in cls.file_options, f"option_keywords[{name!r}]: not a file option"
        assert all(isinstance(k, str) for k in keywords), f"option_keywords[{name!r}] are strings"
    for name in cls.list_options:
        default = signature.parameters[name].default
        assert default is None or isinstance(default, (list, tuple)), f"list option {name!r}: default a list or None"
    if cls.steps_option is not None:
        assert cls.steps_option in names, "steps_option names an option"

        assert cls.iter_steps is not ForceSource.iter_steps, "a source with steps_option implements iter_steps"


def check_file_options_are_paths(cls, sample_path=None, options=None) -> None:
    """A file option given a file that does not exist is refused, naming that file."""

    options = dict(options or {})
    for name in cls.file_options:
        missing = os.path.join(tempfile.gettempdir(), f"granstat-check-missing-{os.getpid()}", f"no-{name}.file")
        error = _input_error(lambda: _open(cls, sample_path, {**options, name: missing}).read(),
                             f"file option {name!r} = a missing file")
        assert missing in str(error) or (error.file and os.path.basename(missing) in error.file), \
            f"file option {name!r}: the refusal does not name the missing file ({error})"
        assert ForceSource.is_file_option.__func__(cls, name, missing), f"{name!r} is not seen as a file option"


# ----------------------------------------------------------------------------------------- the dataset
def _read(cls, sample_path, options):
    return _open(cls, sample_path, dict(options or {})).read()


def check_dataset(cls, sample_path=None, options=None) -> None:
    """What ``read()`` returns: valid, with units, ragged layout, particle and wall ids, a netCDF round trip."""

    ds = _read(cls, sample_path, options)
    validate(ds)
    for name, variable in ds.variables.items():
        assert "units" in variable.attrs, f"variable {name!r} has no units"
        assert "long_name" in variable.attrs, f"variable {name!r} has no long_name"
    counts = np.asarray(ds.contact_count.values)
    assert ds.contact_count.attrs.get("sample_dimension") == "contact", "contact_count: sample_dimension"
    assert counts.sum() == ds.sizes.get("contact", 0), "contact_count sums to the contacts"
    assert np.array_equal(np.asarray(ds.snapshot_index.values), np.repeat(np.arange(counts.size), counts)), \
        "snapshot_index runs over the snapshots in order"
    if "particle_i" in ds.variables:
        i, j = np.asarray(ds.particle_i.values), np.asarray(ds.particle_j.values)
        assert (i >= 1).all(), ("particle_i is a particle, with a positive id (a wall is particle_j; "
                                "granstat.network reads ids <= 0 as walls)")
        assert (j != 0).all(), "particle_j is a positive particle id or a negative wall id, never 0"
        walls = set(np.unique(j[j < 0]).tolist())
        assert walls <= set(WALL_IDS.values()), f"wall ids {sorted(walls)} are not among {WALL_IDS}"
    with tempfile.TemporaryDirectory() as folder:
        target = os.path.join(folder, "check.nc")
        save(ds, target)
        back = load_dataset(target)
        for name in ds.data_vars:
            a, b = np.asarray(ds[name].values), np.asarray(back[name].values)
            assert a.shape == b.shape and (np.array_equal(a, b, equal_nan=a.dtype.kind == "f")), \
                f"variable {name!r} changes in the netCDF round trip"


def check_provenance(cls, sample_path=None, options=None) -> None:
    """The provenance attributes, the options recorded as JSON, the same contacts when read twice."""

    source = _open(cls, sample_path, dict(options or {}))
    ds = source.read()
    for attribute in PROVENANCE:
        assert attribute in ds.attrs, f"the dataset has no {attribute!r} attribute"
    assert ds.attrs["source"] == cls.name, f"attribute source is {ds.attrs['source']!r}, not {cls.name!r}"
    recorded = json.loads(ds.attrs["source_options"])
    expected = to_jsonable(dict(source.options))
    for key, value in expected.items():
        assert recorded.get(key) == value, f"source_options records {key}={recorded.get(key)!r}, not {value!r}"
    if sample_path is not None:
        assert recorded.get("path") == to_jsonable(source.path if not isinstance(sample_path, (list, tuple))
                                                   else list(source.paths)), "source_options records the path"
    again = _open(cls, sample_path, dict(options or {})).read()
    assert np.array_equal(ds.normal_force.values, again.normal_force.values), "reading twice gives other forces"
    repr(source)


def check_detection(cls, sample_path=None, options=None) -> None:
    """``guess_can_open`` accepts the sample (when its extension is declared); a missing file is not an error."""
    if not cls.requires_path or sample_path is None or isinstance(sample_path, (list, tuple)):
        return
    text = os.fspath(sample_path)
    if cls.file_extensions and text.lower().endswith(tuple(e.lower() for e in cls.file_extensions)):
        assert cls.guess_can_open(text), f"guess_can_open does not recognise the sample {text}"
    answer = cls.guess_can_open(os.path.join(tempfile.gettempdir(), "granstat-check-missing" +
                                             (cls.file_extensions[0] if cls.file_extensions else "")))
    assert isinstance(answer, bool), "guess_can_open answers True or False"


# ----------------------------------------------------------------------------------------- refusals
def check_unknown_option(cls, sample_path=None, options=None) -> None:
    """An option ``__init__`` does not take is refused, naming it."""
    error = _input_error(lambda: _open(cls, sample_path, {**dict(options or {}), "no_such_option": 1}),
                         "an unknown option")
    assert "no_such_option" in str(error), f"the refusal of an unknown option does not name it ({error})"


def check_missing_file(cls, sample_path=None, options=None) -> None:
    """A path that does not exist is refused, naming the file."""
    if not cls.requires_path:
        return
    missing = os.path.join(tempfile.gettempdir(), f"granstat-check-{os.getpid()}", "missing-file"
                           + (cls.file_extensions[0] if cls.file_extensions else ".txt"))
    error = _input_error(lambda: _open(cls, missing, dict(options or {})).read(), "a missing file")
    assert missing in str(error), f"the refusal of a missing file does not name it ({error})"


def _copy_beside(sample_path: str, folder: str) -> str:
    """Copy the sample and the files beside it with the same stem (its companions) into ``folder``."""
    source_folder = os.path.dirname(os.path.abspath(sample_path))
    stem = os.path.basename(sample_path).split(".")[0]
    for name in os.listdir(source_folder):
        full = os.path.join(source_folder, name)
        if os.path.isfile(full) and (name.split(".")[0] == stem or name.startswith(stem)):
            shutil.copy(full, os.path.join(folder, name))
    return os.path.join(folder, os.path.basename(sample_path))


def check_empty_and_truncated_file(cls, sample_path=None, options=None) -> None:
    """An empty file and a copy of the sample cut in the middle of a line are refused, naming the file."""
    if not cls.requires_path or sample_path is None or isinstance(sample_path, (list, tuple)):
        return
    with tempfile.TemporaryDirectory() as folder:
        copy = _copy_beside(os.fspath(sample_path), folder)
        with open(copy, "rb") as handle:
            data = handle.read()
        with open(copy, "wb"):
            pass
        error = _input_error(lambda: _open(cls, copy, dict(options or {})).read(), "an empty file")
        assert copy in str(error), f"the refusal of an empty file does not name it ({error})"
        cut = _cut_point(data)
        with open(copy, "wb") as handle:
            handle.write(data[:cut])
        error = _input_error(lambda: _open(cls, copy, dict(options or {})).read(),
                             f"the sample cut short at byte {cut} of {len(data)}")
        assert copy in str(error), f"the refusal of a truncated file does not name it ({error})"


def check_byte_order_mark(cls, sample_path=None, options=None) -> None:
    """A copy of the sample that starts with a UTF-8 byte-order mark reads as the sample where the source declares
    ``byte_order_mark``, and is refused naming the file where it does not."""
    if not cls.requires_path or sample_path is None or isinstance(sample_path, (list, tuple)):
        return
    options = dict(options or {})
    with tempfile.TemporaryDirectory() as folder:
        copy = _copy_beside(os.fspath(sample_path), folder)
        with open(copy, "rb") as handle:
            data = handle.read()
        with open(copy, "wb") as handle:
            handle.write(b"\xef\xbb\xbf" + data)
        if not cls.byte_order_mark:
            error = _input_error(lambda: _open(cls, copy, options).read(), "a file starting with a byte-order mark")
            assert copy in str(error), f"the refusal of a file with a byte-order mark does not name it ({error})"
            return
        try:
            marked = _open(cls, copy, options).read()
        except InputError as error:
            raise AssertionError(f"the source declares byte_order_mark, and refuses a copy of the sample that starts "
                                 f"with one ({error})") from None
        plain = _open(cls, sample_path, options).read()
        assert np.array_equal(marked.normal_force.values, plain.normal_force.values), \
            "a byte-order mark at the top changes the normal forces read"


def _cut_point(data: bytes) -> int:
    """A byte in the middle of a line (between two fields of it) in the last third of the data."""
    if data[:2] == b"\x1f\x8b":  # compressed: any cut ends the stream early
        return max(1, (2 * len(data)) // 3)
    start = (2 * len(data)) // 3
    for at in range(start, len(data) - 1):
        before, here = data[at - 1:at], data[at:at + 1]
        if here in (b" ", b",", b"\t", b";") and before not in (b"\n", b" ", b",", b"\t", b";"):
            return at
    return max(1, len(data) - 2)


# ----------------------------------------------------------------------------------------- steps
def check_steps(cls, sample_path=None, options=None) -> None:
    """``iter_steps`` yields one snapshot per step, as ``read()`` makes them, and resumes from its state."""
    if cls.steps_option is None:
        return
    source = _open(cls, sample_path, dict(options or {}))
    whole = source.read()
    steps = list(_open(cls, sample_path, dict(options or {})).iter_steps())
    assert len(steps) == whole.sizes["snapshot"], "iter_steps yields one dataset per step"
    for k, (part, state) in enumerate(steps):
        assert part.sizes["snapshot"] == 1, "each step is a one-snapshot dataset"
        sl = contact_slice(whole, k)
        assert np.array_equal(part.normal_force.values, whole.normal_force.values[sl]), \
            f"step {k} differs from snapshot {k} of read()"
        assert isinstance(state, dict), "a state is a dict of arrays and scalars"
        assert "platform" in part.attrs, f"step {k} records the platform it ran on (granstat.provenance)"
    if len(steps) > 1:
        resumed = list(_open(cls, sample_path, dict(options or {})).iter_steps(steps[0][1]))
        assert len(resumed) == len(steps) - 1, "iter_steps(state) continues after the state's step"
        assert np.array_equal(resumed[0][0].normal_force.values, steps[1][0].normal_force.values), \
            "a resumed run differs from the uninterrupted one"


def check_lazy(cls, sample_path=None, options=None) -> None:
    """A source with a ``chunks`` option reads lazily (``chunks="snapshot"``) the same dataset it reads eagerly."""
    if "chunks" not in cls.option_names() or (options or {}).get("chunks") is not None:
        return
    eager = _read(cls, sample_path, options)
    lazy = _read(cls, sample_path, {**dict(options or {}), "chunks": "snapshot"})
    assert set(lazy.data_vars) == set(eager.data_vars), "the lazy dataset has other variables than the eager one"
    if eager.sizes["snapshot"] > 1:  # one snapshot may be read at once
        assert any(getattr(v.data, "chunks", None) is not None for v in lazy.data_vars.values()), \
            "chunks='snapshot' gives no dask-backed variable for a series"
    for name in eager.data_vars:
        a, b = np.asarray(eager[name].values), np.asarray(lazy[name].values)
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), \
            f"variable {name!r} differs between the lazy and the eager read"


SOURCE_CHECKS = (check_declarations, check_dataset, check_provenance, check_detection, check_unknown_option,
                 check_missing_file, check_empty_and_truncated_file, check_byte_order_mark, check_file_options_are_paths,
                 check_steps, check_lazy)


def source_checks(cls, sample_path=None, **options) -> Iterator[tuple[str, Callable[[], None]]]:
    """``(name, check)`` for each check of a source: ``check()`` runs it on ``cls`` and the sample."""
    cls = _source_class(cls)
    for check in SOURCE_CHECKS:
        yield check.__name__, (lambda check=check: check(cls, sample_path, options))


def check_source(cls, sample_path=None, **options) -> None:
    """Run every check of a source (module docstring) on ``cls`` (a class or a registered name).

    Parameters
    ----------
    cls : type or str
        The :class:`granstat.ForceSource` subclass, or its registered name.
    sample_path : str, optional
        A small input file the source reads (None for a simulator).
    **options
        Options for every read (a small simulation, say).

    Raises
    ------
    AssertionError
        Naming the first check that fails and why.
    """
    for name, check in source_checks(cls, sample_path, **options):
        try:
            check()
        except AssertionError as error:
            raise AssertionError(f"{getattr(_source_class(cls), '__name__', cls)}: {name}: {error}") from error


# ----------------------------------------------------------------------------------------- models
def _model(cls):

    if isinstance(cls, str):
        return models.get(cls)
    return cls() if inspect.isclass(cls) else cls


def check_model_declarations(model) -> None:
    """Name, parameters with bounds and defaults inside them, the equation."""
    assert isinstance(model.name, str) and model.name, "name is a non-empty string"
    assert model.parameters and all(isinstance(p, str) for p in model.parameters), "parameters are names"
    for p in model.parameters:
        if p in model.fixed:
            continue
        assert p in model.bounds, f"parameter {p!r} has no bounds"
        low, high = model.bounds[p]
        assert low < high, f"bounds of {p!r} are empty"
        assert p in model.defaults and low <= model.defaults[p] <= high, f"default of {p!r} outside its bounds"
    assert callable(model.density), "density is a function"


def check_model_density(model) -> None:
    """At the defaults the density is finite, >= 0, integrates to 1 on f >= 0, and logpdf is its log."""
    from scipy import integrate

    f = np.linspace(0.0, 6.0, 121)[1:]
    p = np.asarray(model.pdf(f), dtype=float)
    assert p.shape == f.shape and np.all(np.isfinite(p)) and np.all(p >= 0), "pdf is finite and >= 0"
    total = integrate.quad(lambda x: float(model.pdf(np.array([x]))[0]), 0.0, np.inf, limit=200)[0]
    assert abs(total - 1.0) < 1e-3, f"the density integrates to {total:.6g}, not 1"
    with np.errstate(divide="ignore"):
        log_p = np.asarray(model.logpdf(f), dtype=float)
    positive = p > 1e-300
    np.testing.assert_allclose(log_p[positive], np.log(p[positive]), rtol=1e-6, atol=1e-8,
                               err_msg="logpdf is the log of pdf")


def check_model_distribution(model) -> None:
    """cdf rises from 0 to 1 as the integral of pdf, ppf inverts it, rvs draws from it."""
    from scipy import integrate

    f = np.array([0.25, 0.5, 1.0, 1.5, 2.5])
    cdf = np.asarray(model.cdf(f), dtype=float)
    assert np.all(np.diff(cdf) >= 0) and np.all((cdf >= 0) & (cdf <= 1)), "cdf is a distribution function"
    integral = np.array([integrate.quad(lambda x: float(model.pdf(np.array([x]))[0]), 0.0, x)[0] for x in f])
    np.testing.assert_allclose(cdf, integral, atol=2e-4, err_msg="cdf is the integral of pdf")
    q = np.array([0.1, 0.5, 0.9])
    np.testing.assert_allclose(np.asarray(model.cdf(model.ppf(q))), q, atol=1e-4, err_msg="ppf inverts cdf")
    sample = np.asarray(model.rvs(2000, seed=1))
    assert sample.shape == (2000,) and np.all(sample >= 0), "rvs draws non-negative forces"
    assert abs(np.median(sample) - float(model.ppf(np.array([0.5]))[0])) < 0.1 * max(1.0, np.median(sample)), \
        "rvs draws from the model (its median)"
    if getattr(model, "mean_is_one", False):
        assert math.isclose(model.mean(), 1.0, rel_tol=1e-3), "a mean-one model has mean 1"


MODEL_CHECKS = (check_model_declarations, check_model_density, check_model_distribution)


def model_checks(cls) -> Iterator[tuple[str, Callable[[], None]]]:
    """``(name, check)`` for each check of a model."""
    model = _model(cls)
    for check in MODEL_CHECKS:
        yield check.__name__, (lambda check=check: check(model))


def check_model(cls) -> None:
    """Run every check of a model (a :class:`granstat.models.ForceModel` subclass, instance or name)."""
    for name, check in model_checks(cls):
        try:
            check()
        except AssertionError as error:
            raise AssertionError(f"model {_model(cls).name!r}: {name}: {error}") from error
