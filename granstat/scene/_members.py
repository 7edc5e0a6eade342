"""Sweep expansion: the members that a scene's cases and sweep axes make.

A scene's members are the cases (``[[source.case]]``, one when there are
none) times the sweep of each case:

* a sweep axis is an option of ``[sweep]``, or an option of ``[source]`` or a
  case whose value is a list where the source expects one value (a list of
  lists where it expects a list: :func:`granstat.scene._source_options.expects_list`);
* ``[sweep] mode = "product"`` (the default) takes every combination of the
  axes' values, ``mode = "zip"`` the n-th value of every axis together (the
  axes must then be equally long);
* a combination given twice is refused (its member would be counted twice;
  1 and 1.0 are the same value, True and 1 are not).

Each member carries its coordinates (the swept values and, with several
cases, ``case``: the case's label or its number, plus the scalar options that
differ between cases) and a label made of them (``seed-1_material-steel``);
labels that repeat get ``_1``, ``_2``, ... appended.  The members' file
options are taken from the scene file's folder and every member's options are
checked by constructing its source (:func:`validate_member`).
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import re
from typing import Any

from granstat.errors import InputError
from granstat.scene._checks import Checker, resolve_path
from granstat.scene._source_options import expects_list, is_file_option
from granstat.sources import open_source

__all__ = ["Member", "DraftMember", "is_sweep", "format_value", "label_part", "varying_case_keys",
           "expand_cases", "swept_coordinates", "build_members", "validate_member"]

_LABEL_SAFE = re.compile(r"[^A-Za-z0-9.+=-]+")


@dataclasses.dataclass(frozen=True)
class Member:
    """One member of a sweep: its label, the source options and the values that vary."""

    label: str
    options: dict[str, Any]  # every source option given (path included, resolved)
    coords: dict[str, Any]  # the options (and case label) that distinguish members, scalars only


@dataclasses.dataclass
class DraftMember:
    """A member before its label is made unique and its options are resolved and checked.

    ``origin`` maps each option to the key path it came from (for the line of an
    error); ``parts`` are the pieces of its label.
    """

    options: dict[str, Any]
    coords: dict[str, Any]
    origin: dict[str, tuple]
    parts: list[str]


def is_sweep(cls, option: str, value) -> bool:
    """Whether ``option = value`` of source ``cls`` is a sweep axis (a list where one value, or one list, is expected)."""
    if not isinstance(value, list):
        return False
    if expects_list(cls, option):
        return bool(value) and all(isinstance(v, list) for v in value)
    return True


def is_scalar(value) -> bool:
    """Whether ``value`` can be a member coordinate (a string, number or bool)."""
    return isinstance(value, (str, int, float, bool))


def format_value(value) -> str:
    """``value`` as a label piece: whole floats as integers, runs of unsafe characters as ``-``."""
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return _LABEL_SAFE.sub("-", str(value)).strip("-") or "x"


def label_part(key: str, value) -> str:
    """The label piece of option ``key = value``: ``seed-1``, ``loads-0-490``; a path gives its file's stem."""
    if key == "path":
        return format_value(os.path.splitext(os.path.basename(str(value)))[0])
    if isinstance(value, list):
        value = "-".join(format_value(v) for v in value)
    return f"{_LABEL_SAFE.sub('-', key)}-{format_value(value)}"


def varying_case_keys(cases: list[dict], base_options: dict) -> list[str]:
    """The options (sorted) whose value differs between the cases (``[source]``'s value where a case has none)."""
    case_keys = sorted({k for c in cases for k in c if k != "label"})
    return [k for k in case_keys if len({repr(c.get(k, base_options.get(k))) for c in cases}) > 1]


def _member_key(value):
    """What makes two combinations the same member: 1 and 1.0 are the same value; True is not 1."""
    if isinstance(value, (list, tuple)):
        return tuple(_member_key(v) for v in value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ("number", float(value))
    return (type(value).__name__, repr(value))


def _combinations(check: Checker, merged: dict, origin: dict, axes: list[str], mode: str) -> list[tuple]:
    """The value combinations of the sweep ``axes`` (product or zip); a combination given twice is refused."""
    for key in axes:
        if not merged[key]:
            raise check.error("a sweep needs at least one value", origin[key])
    if mode == "zip" and axes:
        lengths = {k: len(merged[k]) for k in axes}
        if len(set(lengths.values())) > 1:
            first = axes[0]
            for key in axes[1:]:
                if lengths[key] != lengths[first]:
                    raise check.error(
                        f"[sweep] mode = 'zip' needs equal lengths: {key} has {lengths[key]} values, "
                        f"{first} has {lengths[first]}",
                        origin[key],
                    )
        combos = list(zip(*(merged[k] for k in axes)))
    else:
        combos = list(itertools.product(*(merged[k] for k in axes)))
    seen: set[str] = set()
    for combo in combos:
        text = repr(_member_key(combo))
        if text in seen:  # the same member twice would be pooled (and counted) twice
            key = next((k for k in axes if len(merged[k]) != len({repr(_member_key(v)) for v in merged[k]})),
                       axes[0])
            shown = ", ".join(f"{k} = {v!r}" for k, v in zip(axes, combo))
            raise check.error(f"the sweep has the member {shown} twice (each member must differ: "
                              f"it would be counted twice)", origin[key], parameter=key)
        seen.add(text)
    return combos


def _case_coordinates(cases: list[dict], index: int, merged: dict, varying: list[str],
                      axes: list[str]) -> tuple[dict[str, Any], list[str]]:
    """The coordinates and label pieces that case ``index`` gives each of its members."""
    case = cases[index]
    coords: dict[str, Any] = {}
    parts: list[str] = []
    if len(cases) > 1:
        coords["case"] = case.get("label", str(index))
    for key in varying:
        value = merged.get(key)
        if is_scalar(value):
            coords[key] = value
            if "label" not in case and key not in axes:
                parts.append(label_part(key, value))
    if len(cases) > 1 and ("label" in case or not parts):
        parts = [format_value(coords["case"])]
    return coords, parts


def expand_cases(check: Checker, cls, cases: list[dict], base_options: dict, explicit_axes: dict,
                 mode: str) -> list[DraftMember]:
    """Every member of every case, in order: case by case, each case's sweep combinations in order.

    Parameters
    ----------
    check : Checker
        Names the scene file and line of what it refuses.
    cls : type
        The source class (which options expect a list).
    cases : list of dict
        The ``[[source.case]]`` tables (``[{}]`` for none).
    base_options : dict
        The options of ``[source]`` (without ``name`` and ``case``).
    explicit_axes : dict
        The sweep axes of ``[sweep]``: option -> list of values.
    mode : {"product", "zip"}
        How the axes combine.
    """
    varying = varying_case_keys(cases, base_options)
    drafts: list[DraftMember] = []
    for index, case in enumerate(cases):
        merged = {**base_options, **{k: v for k, v in case.items() if k != "label"}}
        origin = {k: ("source", "case", index, k) if k in case else ("source", k) for k in merged}
        for key, value in explicit_axes.items():
            merged[key] = value
            origin[key] = ("sweep", key)
        axes = [k for k, v in merged.items() if (k in explicit_axes) or is_sweep(cls, k, v)]
        combos = _combinations(check, merged, origin, axes, mode)
        case_coords, case_parts = _case_coordinates(cases, index, merged, varying, axes)
        for combo in combos:
            options = dict(merged)
            coords = dict(case_coords)
            parts = list(case_parts)
            for key, value in zip(axes, combo):
                options[key] = value
                if is_scalar(value):
                    coords[key] = value
                parts.append(label_part(key, value))
            drafts.append(DraftMember(options=options, coords=coords, origin=dict(origin), parts=parts))
    return drafts


def swept_coordinates(check: Checker, drafts: list[DraftMember]) -> list[str]:
    """The coordinate names of all members, in order of first appearance; every member gets each (None if absent).

    The values of one coordinate must share a type (ints and floats mix).
    """
    swept: list[str] = []
    for draft in drafts:
        for key in draft.coords:
            if key not in swept:
                swept.append(key)
    for draft in drafts:
        for key in swept:
            draft.coords.setdefault(key, None)
    for key in swept:
        kinds = {type(d.coords[key]) for d in drafts if d.coords[key] is not None}
        if kinds - {int, float} and len(kinds) > 1:
            raise check.error(f"the values of a swept option must share one type, got {sorted(k.__name__ for k in kinds)}",
                              ("source", key))
    return swept


def build_members(check: Checker, cls, drafts: list[DraftMember], name: str, base: str) -> list[Member]:
    """The members: unique labels (the scene's ``name`` for a member with no label pieces), file options
    taken from the folder ``base``, and options checked by constructing each member's source."""
    members: list[Member] = []
    seen: dict[str, int] = {}
    for draft in drafts:
        resolved = {k: (resolve_path(v, base) if is_file_option(cls, k, v) else v) for k, v in draft.options.items()}
        label = "_".join(draft.parts) or format_value(name)
        if label in seen:
            seen[label] += 1
            label = f"{label}_{seen[label]}"
        else:
            seen[label] = 0
        validate_member(check, cls, resolved, draft.origin)
        members.append(Member(label=label, options=resolved, coords=draft.coords))
    if len({m.label for m in members}) != len(members):  # a made-up "a_1" can meet a given "a_1"
        raise InputError("sweep members have clashing labels", file=check.file)
    return members


def validate_member(check: Checker, cls, options: dict, origin: dict) -> None:
    """Construct the member's source from ``options``; its refusal names the key (and line) it came from."""
    options = dict(options)
    path = options.pop("path", None)
    if cls.requires_path and path is None:
        raise check.error(f"source {cls.name!r} reads files: give path = \"...\"", ("source",), parameter="path")
    try:
        open_source(cls, path, **options)
    except InputError as error:
        key = error.parameter if error.parameter in origin else ("path" if error.file and "path" in origin else None)
        where = origin.get(key, ("source",))
        message = error.message
        if error.file and key != "path":
            message = f"{message} ({error.file})"
        raise check.error(message, where, parameter=error.parameter) from None
