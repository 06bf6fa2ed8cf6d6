"""Load a case file, apply command-line overrides, validate; turn every failure into CaseError.

Overrides: each leaf of the schema is a PETSc option named by its path joined with '_'
(``time: {dt}`` → ``-time_dt 0.005``, ``output: {dir}`` → ``-output_dir DIR``).  Values are
parsed as YAML scalars/lists (``-grid_cells '[128, 128]'``).
"""
import inspect
import os
import re

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import CaseError
from .base import Section


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 1e-3 / 2E5 (no dot) as floats, as PETSc users write them."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _yaml(text):
    return yaml.load(text, Loader=_Loader)


def problem_schemas():
    """problem name → schema class: every scene of hpm_petsc/scenes/ plus the §2 model
    problems (imported lazily so a bad import names itself)."""
    from ..scenes import all_scenes
    schemas = {name: scene.Case for name, scene in all_scenes().items()}
    try:
        from ..adiabatic.schema import SlowFastCase, TwoOscillatorsCase, VaryingOscillatorCase
    except ImportError:
        pass
    else:
        schemas.update(varying_oscillator=VaryingOscillatorCase, slow_fast=SlowFastCase,
                       two_oscillators=TwoOscillatorsCase)
    return schemas


def _is_section(annotation):
    return inspect.isclass(annotation) and issubclass(annotation, BaseModel)


def leaves(cls, prefix=()):
    """[(path tuple, FieldInfo)] for every overridable leaf of a schema class."""
    out = []
    for name, info in cls.model_fields.items():
        if not prefix and name == "problem":
            continue
        if _is_section(info.annotation):
            out.extend(leaves(info.annotation, prefix + (name,)))
        else:
            out.append((prefix + (name,), info))
    return out


def option_name(path):
    return "_".join(path)


def _get(tree, path):
    for p in path:
        if not isinstance(tree, dict) or p not in tree:
            return None
        tree = tree[p]
    return tree


def _set(tree, path, value):
    for p in path[:-1]:
        nxt = tree.get(p)
        if not isinstance(nxt, dict):
            nxt = {}
            tree[p] = nxt
        tree = nxt
    tree[path[-1]] = value


def read_yaml(path):
    """The case file as a dict, or CaseError (missing, unreadable, empty, not YAML, not a mapping)."""
    if not os.path.exists(path):
        raise CaseError(path, None, "no such case file")
    if os.path.isdir(path):
        raise CaseError(path, None, "is a directory, expected a YAML case file")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(path, None, f"cannot read case file ({exc.__class__.__name__})") from None
    try:
        raw = _yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise CaseError(path, None, f"not valid YAML{where}: {problem}") from None
    if raw is None:
        raise CaseError(path, None, "empty case file (expected a YAML mapping with 'problem: ...')")
    if not isinstance(raw, dict):
        raise CaseError(path, None, f"expected a YAML mapping at top level, got {type(raw).__name__}")
    return raw


def _describe(err):
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        return "unknown key"
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if "input" in err and kind not in ("missing",) and not isinstance(err["input"], dict):
        got = repr(err["input"])
        if len(got) > 60:
            got = got[:57] + "..."
        msg = f"{msg} (got {got})"
    return msg


def _located(err):
    ctx_err = (err.get("ctx") or {}).get("error")
    key = getattr(ctx_err, "key", None)
    if key is not None:
        return tuple(key.split("."))
    return tuple(str(p) for p in err.get("loc", ()))


def load_case(path, options=None):
    """Validated case model.  `options` maps option names (no dash) to strings (PETSc options)."""
    options = options or {}
    raw = read_yaml(path)
    schemas = problem_schemas()
    problem = raw.get("problem")
    if problem is None:
        raise CaseError(path, "problem", f"missing; expected one of {', '.join(sorted(schemas))}")
    if not isinstance(problem, str) or problem not in schemas:
        raise CaseError(path, "problem", f"unknown problem {problem!r}; expected one of "
                        f"{', '.join(sorted(schemas))}")
    cls = schemas[problem]
    known = {option_name(p): p for p, _ in leaves(cls)}
    sections = {name for name, info in cls.model_fields.items() if _is_section(info.annotation)}
    overridden = {}
    for opt, value in options.items():
        if opt in known:
            try:
                parsed = _yaml(value) if value != "" else None
            except yaml.YAMLError:
                raise CaseError("command line", f"-{opt}", f"cannot parse value {value!r}") from None
            if parsed is None:
                raise CaseError("command line", f"-{opt}", "needs a value")
            _set(raw, known[opt], parsed)
            overridden[known[opt]] = opt
        elif opt.split("_")[0] in sections:
            raise CaseError("command line", f"-{opt}",
                            f"unknown option (see -help for the options of a '{problem}' case)")
    try:
        return cls.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = _located(err)
        for p, opt in overridden.items():
            if loc[:len(p)] == p:
                raise CaseError("command line", f"-{opt}", _describe(err)) from None
        raise CaseError(path, ".".join(loc) or None, _describe(err)) from None


def help_lines(case):
    """'-option  value   description' for every leaf of a validated case."""
    lines = [f"Case options of a '{case.problem}' case (value shown: this case's):"]
    for path, info in leaves(type(case)):
        value = case
        for p in path:
            value = getattr(value, p)
        if isinstance(value, BaseModel):
            value = value.model_dump()
        if isinstance(value, list):
            value = [v.model_dump() if isinstance(v, BaseModel) else v for v in value]
        desc = info.description or ""
        lines.append(f"  -{option_name(path):<32s} {str(value):<18s} {desc}")
    return lines


__all__ = ["load_case", "leaves", "option_name", "help_lines", "read_yaml", "Section"]
