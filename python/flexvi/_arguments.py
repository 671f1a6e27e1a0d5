"""Argument checks for every function of the compiled module, from its own signature.

pybind11 answers a misspelt keyword or a wrong type with a dump of every overload's
signature, and a float argument takes NaN and infinity. Each public callable of
flexvi._flexvi is wrapped once here: its pybind11 signature line (the first line of its
docstring) gives the parameters, their kinds and their C++ types, and before the call

- the arguments are bound to the parameters: an unknown keyword, one argument too many or
  a missing one is a one-line TypeError naming it (and the valid keywords);
- each argument of a typed parameter (int, float, bool, str, list[...], a fixed-size
  array, a flexvi class) is checked as pybind11 would convert it: a TypeError
  "f(): argument 'x' must be <type>, not <type>";
- every float (also inside a list of floats or a float array) must be finite, as on the
  command line: flexvi.Error (a ValueError) otherwise.

Parameters typed `object` are converted by the module itself, which raises
TypeError("argument 'x' must be ...") naming them; the function's name is put first here.
After the call, the warnings a result carries (its `warnings`) are issued through
warnings.warn with the category flexvi.Warning, attributed to the caller's line.
"""
import difflib
import functools
import inspect
import math
import numbers
import operator
import os
import re
import warnings as _warnings

import numpy as _np

_INT32 = (-(2 ** 31), 2 ** 31 - 1)
_UINT64 = (0, 2 ** 64 - 1)


class _Param:
    __slots__ = ("name", "type", "default", "kind")

    def __init__(self, name, type_, default, kind):
        self.name, self.type, self.default, self.kind = name, type_, default, kind

    @property
    def has_default(self):
        return self.default is not None


class _DefaultText:
    """A default shown as pybind11 states it (help() and inspect.signature)."""

    def __init__(self, text):
        self.text = text

    def __repr__(self):
        return self.text


def _split_top_level(text):
    """Splits at commas outside brackets and quotes."""
    parts, depth, quote, start = [], 0, None, 0
    for i, c in enumerate(text):
        if quote:
            if c == quote:
                quote = None
        elif c in "'\"":
            quote = c
        elif c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    if text[start:].strip():
        parts.append(text[start:].strip())
    return parts


def parse_signature(doc, name):
    """The parameters of pybind11's signature line `name(a: int, *, b: float = 1.0) -> T`,
    or None when there is none (overloads)."""
    if not doc:
        return None
    line = doc.strip().splitlines()[0]
    if not line.startswith(name + "("):
        return None
    depth = 0
    for end in range(len(name), len(line)):
        depth += line[end] == "("
        depth -= line[end] == ")"
        if depth == 0:
            break
    params, kind = [], inspect.Parameter.POSITIONAL_OR_KEYWORD
    for part in _split_top_level(line[len(name) + 1:end]):
        if part == "*":
            kind = inspect.Parameter.KEYWORD_ONLY
            continue
        head, eq, default = part.partition(" = ")
        pname, _, ptype = head.partition(": ")
        params.append(_Param(pname.strip(), ptype.strip(), default.strip() if eq else None, kind))
    return params


def _type_name(value):
    t = type(value)
    return t.__name__ if t.__module__ in ("builtins", "numpy") else t.__module__.split(".")[0] + "." + t.__name__


def _describe(ptype):
    if ptype.startswith("numpy.ndarray"):
        shape = re.findall(r"\[(\d+), (\d+)\]", ptype)
        if shape:
            r, c = shape[0]
            return "a %s-vector of numbers" % r if c == "1" else "a %sx%s array of numbers" % (r, c)
        return "an array of numbers"
    if ptype.startswith("flexvi._flexvi."):
        return "flexvi." + ptype.rsplit(".", 1)[1]
    return ptype


# Lists the module bounds, by argument name: their length is checked before any item is
# converted (range(10**7) took 7 s to convert before the module refused it). The module
# checks the same bound (python/flexvi_module.cc).
_MAX_ITEMS = {"thresholds": (1000, "each one is a hand-eye solve, as the command line's --thresholds")}


class _Refused(Exception):
    """A value that does not convert: (message, exception type)."""


def _check_value(ptype, value, name, classes, unsigned=False):
    """Raises _Refused(text, TypeError | ValueError) unless pybind11 converts `value` (of the
    argument `name`) to the C++ type `ptype`, and any float in it is finite. `unsigned`: a
    uint64_t (the seeds)."""
    what = "argument '%s'" % name
    if name == "progress" and ptype == "object":  # every long call's, checked before the work
        if value is not None and not callable(value):
            raise _Refused("%s must be callable(stage, done, total) or None, not %s" % (what, _type_name(value)), TypeError)
        return
    if ptype in ("object", "numpy.ndarray") or ptype.startswith(("Callable", "Optional")) or not ptype:
        return  # converted, and its type named on a mistake, by the module itself
    if ptype == "float":
        if isinstance(value, (str, bytes)) or not (hasattr(type(value), "__float__") or hasattr(type(value), "__index__")):
            raise _Refused("%s must be float, not %s" % (what, _type_name(value)), TypeError)
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            raise _Refused("%s must be a float, not %r" % (what, value), TypeError)
        if not math.isfinite(v):
            raise _Refused("%s must be a finite number, not %s" % (what, v), ValueError)
        return
    if ptype == "int":
        if isinstance(value, float) or not hasattr(type(value), "__index__"):
            raise _Refused("%s must be int, not %s" % (what, _type_name(value)), TypeError)
        v = operator.index(value)
        lo, hi = _UINT64 if unsigned else _INT32
        if not lo <= v <= hi:
            raise _Refused("%s must be an integer in %d..%d, not %d" % (what, lo, hi, v), ValueError)
        return
    if ptype == "bool":
        if not (value is None or hasattr(type(value), "__bool__")) or isinstance(value, (str, bytes)):
            raise _Refused("%s must be bool, not %s" % (what, _type_name(value)), TypeError)
        return
    if ptype == "str":
        if not isinstance(value, (str, bytes)):
            raise _Refused("%s must be str, not %s" % (what, _type_name(value)), TypeError)
        return
    m = re.fullmatch(r"(?:list|List)\[(.*)\]", ptype)
    if m:
        if isinstance(value, (str, bytes)) or not hasattr(type(value), "__len__") or not hasattr(type(value), "__getitem__"):
            raise _Refused("%s must be a list of %s, not %s" % (what, _describe(m.group(1)), _type_name(value)), TypeError)
        if name in _MAX_ITEMS and len(value) > _MAX_ITEMS[name][0]:
            limit, why = _MAX_ITEMS[name]
            raise _Refused("%s holds %d values; the limit is %d (%s)" % (what, len(value), limit, why), ValueError)
        if m.group(1) == "float":  # at numpy's speed when every item is a finite number
            try:
                a = _np.asarray(value)
                if a.ndim == 1 and a.dtype.kind in "biuf" and _np.all(_np.isfinite(a)):
                    return
            except (TypeError, ValueError):
                pass
        for i, item in enumerate(value):
            _check_value(m.group(1), item, "%s[%d]" % (name, i), classes, unsigned)
        return
    if ptype.startswith("numpy.ndarray"):
        try:
            a = _np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise _Refused("%s must be %s, not %s" % (what, _describe(ptype), _type_name(value)), TypeError)
        shape = re.findall(r"\[(\d+), (\d+)\]", ptype)
        if shape:
            r, c = map(int, shape[0])
            vector = c == 1 and a.size == r and a.ndim in (1, 2) and (a.ndim == 1 or 1 in a.shape)
            if a.shape != (r, c) and not vector:
                raise _Refused("%s must be %s, not of shape %s" % (what, _describe(ptype), a.shape), TypeError)
        if not _np.all(_np.isfinite(a)):
            raise _Refused("%s must hold finite numbers, not NaN or infinity" % what, ValueError)
        return
    cls = classes.get(ptype.rsplit(".", 1)[-1]) if ptype.startswith("flexvi.") else None
    if cls is not None and not isinstance(value, cls):
        raise _Refused("%s must be %s, not %s" % (what, _describe(ptype), _type_name(value)), TypeError)


def _one_line(text):
    return " ".join(str(text).split())


def checked(fn, error, warning, classes, name=None, method=False):
    """`fn` (a pybind11 function, or a class's __init__ with method=True) with its
    arguments checked before the call and its result's warnings issued after it."""
    name = name or fn.__name__
    params = parse_signature(fn.__doc__, "__init__" if method else fn.__name__)
    if params is None:
        return fn
    if method:
        params = params[1:]  # self
    shown = name + "()"
    by_name = {p.name: p for p in params}
    positional = [p for p in params if p.kind == inspect.Parameter.POSITIONAL_OR_KEYWORD]
    names_text = ", ".join(p.name for p in params) or "none"

    def bind(args, kwargs):
        if len(args) > len(positional):
            raise TypeError("%s takes at most %d positional argument%s (%s), %d given%s" % (
                shown, len(positional), "" if len(positional) == 1 else "s",
                ", ".join(p.name for p in positional) or "none", len(args),
                "; the others are keywords: " + names_text if len(positional) < len(params) else ""))
        values = {p.name: v for p, v in zip(positional, args)}
        for key, v in kwargs.items():
            if key not in by_name:
                close = difflib.get_close_matches(key, list(by_name), n=1, cutoff=0.6)
                raise TypeError("%s got an unknown keyword argument '%s'%s; its arguments are: %s" % (
                    shown, key, " (did you mean '%s'?)" % close[0] if close else "", names_text))
            if key in values:
                raise TypeError("%s got argument '%s' twice (by position and by keyword)" % (shown, key))
            values[key] = v
        return values

    def call(*args, **kwargs):
        inner = args[1:] if method else args
        values = bind(inner, kwargs)
        for key, v in values.items():
            try:
                _check_value(by_name[key].type, v, key, classes, unsigned=key == "seed")
            except _Refused as r:
                text, kind = r.args
                raise (error if kind is ValueError else TypeError)("%s: %s" % (shown, text)) from None
        missing = [p.name for p in params if not p.has_default and p.name not in values]
        if missing:
            raise TypeError("%s is missing the required argument%s %s" % (
                shown, "" if len(missing) == 1 else "s", ", ".join("'%s'" % m for m in missing)))
        try:
            result = fn(*args, **kwargs)
        except TypeError as e:
            text = str(e)
            if text.startswith("argument '"):
                raise TypeError("%s: %s" % (shown, text)) from None
            if "incompatible " in text and "arguments" in text:  # not foreseen above: still one line
                raise TypeError("%s: the arguments do not convert to %s" % (
                    shown, _one_line(fn.__doc__.strip().splitlines()[0]))) from None
            raise
        except RuntimeError as e:
            if "Unable to cast Python instance" in str(e):
                raise TypeError("%s: an argument has the wrong type (%s)" % (shown, names_text)) from None
            raise
        if not method:
            for w in getattr(result, "warnings", None) or ():
                _warnings.warn(w, warning, stacklevel=2)
        return result

    functools.update_wrapper(call, fn)
    try:
        sig = [inspect.Parameter("self", inspect.Parameter.POSITIONAL_ONLY)] if method else []
        sig += [inspect.Parameter(p.name, p.kind, default=_DefaultText(p.default) if p.has_default
                                  else inspect.Parameter.empty) for p in params]
        call.__signature__ = inspect.Signature(sig)
    except ValueError:
        pass
    return call


def wrap_module(namespace, native, error, warning):
    """Replaces each public function of `native` in `namespace` by its checked form, and
    checks the arguments of each class's constructor."""
    classes = {k: v for k, v in vars(native).items() if isinstance(v, type)}
    for key, value in list(vars(native).items()):
        if key.startswith("_"):
            continue
        if isinstance(value, type) and not issubclass(value, BaseException):
            init = value.__dict__.get("__init__")
            if init is not None and init.__doc__:
                value.__init__ = checked(init, error, warning, classes, name=key, method=True)
        elif callable(value) and type(value).__name__ == "builtin_function_or_method":
            namespace[key] = checked(value, error, warning, classes)
