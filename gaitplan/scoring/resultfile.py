"""Reading a saved result (.npz) without trusting it (docs/model.md, "Result files").

A result file is a zip archive of ``.npy`` members: ``meta`` (a JSON string: the
scalars, the model options, the constraint summaries) and one member per array
field of the result class. Everything is checked before anything large is
allocated:

1. the archive's directory: every expected member present, each member's
   uncompressed size (from the zip directory; ``zipfile`` never inflates a member
   beyond it) under :data:`MAX_MEMBER_BYTES`, the total under :data:`MAX_FILE_BYTES`;
2. the ``meta`` member: a 0-d string array of at most :data:`MAX_META_BYTES`,
   valid JSON whose every field has the type the result class declares (the
   error names the field, e.g. ``meta.options.method``);
3. every array member's ``.npy`` header: a numeric dtype (never an object array,
   so no pickle), a shape matching the file's own metadata (N samples from ``t``,
   at most :data:`MAX_SAMPLES`; J joints from ``joint_names``), and a data size
   equal to the member's size;

and only then are the arrays read.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import types
import typing
import zipfile
from pathlib import Path

import numpy as np

from gaitplan.exceptions import GaitplanError, ResultFileError

#: Format tag of the result files written now (2: with the problem's settings; 3: with
#: the whole body and the drives of the physical model).
RESULT_FORMAT = "gaitplan.EvalResult/3"
#: The format tags read (a field added since the first has a default for older files).
READABLE_FORMATS = ("gaitplan.EvalResult/1", "gaitplan.EvalResult/2", RESULT_FORMAT)

#: Most samples (rows of ``t``) a result may have.
MAX_SAMPLES = 200_000
#: Most columns of a 2-D array (joints, coordinates) and most joints.
MAX_COLUMNS = 256
#: Largest uncompressed ``meta`` member [bytes].
MAX_META_BYTES = 1 << 20
#: Largest uncompressed array member [bytes].
MAX_MEMBER_BYTES = 1 << 28
#: Largest uncompressed total [bytes].
MAX_FILE_BYTES = 1 << 30

#: Columns of the arrays whose second dimension is fixed ("J": one per joint).
_COLUMNS = {
    "com": 3,
    "com_vel": 3,
    "com_acc": 3,
    "zmp": 2,
    "left_sole": 3,
    "right_sole": 3,
    "left_sole_vel": 3,
    "right_sole_vel": 3,
    "force": 3,
    "q": "J",
    "qd": "J",
    "tau": "J",
    "power": "J",
    "qdd": "J",
    "current": "J",
    "voltage": "J",
    "motor_speed": "J",
    "base": 3,
    "zmp_mb": 2,
    "wrench_left": 6,
    "wrench_right": 6,
}


def read_result(
    path: str | os.PathLike[str],
    cls: type,
    arrays: tuple[str, ...],
    formats: tuple[str, ...] = READABLE_FORMATS,
    optional: tuple[str, ...] = (),
) -> dict:
    """The constructor arguments of ``cls`` stored in the result file ``path``, checked.

    Args:
        path: The .npz file.
        cls: The result dataclass (its field types are the metadata schema).
        arrays: The names of its array fields (stored as .npy members).
        formats: The accepted format tags.
        optional: Array fields that files of earlier formats lack (their defaults then).

    Raises:
        ResultFileError: the file is missing, not a result archive, corrupt, too
            large, or a member or metadata field is not what the result class
            declares; the message names the member or field.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(path, "no such file")
    try:
        with zipfile.ZipFile(path) as zf:
            return _read(path, zf, cls, arrays, formats, optional)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError) as exc:
        raise ResultFileError(
            path, f"not a readable result file (corrupt archive: {exc})"
        ) from None


def _read(
    path: Path, zf: zipfile.ZipFile, cls: type, arrays: tuple[str, ...], formats, optional=()
) -> dict:
    infos = {i.filename: i for i in zf.infolist()}
    present = tuple(n for n in optional if f"{n}.npy" in infos)
    exclude = set(arrays) | set(optional)
    arrays = (*arrays, *present)
    for name in ("meta", *arrays):
        if f"{name}.npy" not in infos:
            raise ResultFileError(path, f"not a gaitplan result file (no member {name!r})")
    total = sum(i.file_size for i in infos.values())
    if total > MAX_FILE_BYTES:
        raise ResultFileError(path, f"inflates to {total} bytes, more than {MAX_FILE_BYTES}")
    meta_info = infos["meta.npy"]
    if meta_info.file_size > MAX_META_BYTES:
        raise ResultFileError(path, f"member 'meta' is larger than {MAX_META_BYTES} bytes")
    meta_arr = _read_member(path, zf, meta_info, "meta")
    if meta_arr.shape != () or meta_arr.dtype.kind != "U":
        raise ResultFileError(path, "member 'meta' is not a JSON string")
    try:
        meta = json.loads(str(meta_arr))
    except ValueError as exc:
        raise ResultFileError(path, f"member 'meta' is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ResultFileError(path, "member 'meta' is not a JSON object")
    tag = meta.pop("format", None)
    if tag not in formats:
        raise ResultFileError(
            path,
            "not a gaitplan result file (format tag missing)"
            if tag is None
            else f"format {tag!r} is not one this version reads ({', '.join(formats)})",
        )
    kwargs = _check_fields(path, cls, meta, "meta", exclude=exclude, build=False)
    n_joints = len(kwargs["joint_names"])
    if n_joints > MAX_COLUMNS:
        raise ResultFileError(path, f"meta.joint_names: more than {MAX_COLUMNS} joints")

    # The headers of every array first (no data read), then the data.
    headers = {name: _header(path, zf, infos[f"{name}.npy"], name) for name in arrays}
    n_samples = headers["t"][0][0] if len(headers["t"][0]) == 1 else None
    if n_samples is None or n_samples > MAX_SAMPLES:
        raise ResultFileError(
            path, f"member 't' has shape {headers['t'][0]}; expected (N,), N <= {MAX_SAMPLES}"
        )
    for name, (shape, _) in headers.items():
        expected = _expected_shape(name, shape, n_samples, n_joints)
        if shape != expected:
            raise ResultFileError(
                path, f"member {name!r} has shape {shape}; the file's metadata implies {expected}"
            )
    for name in arrays:
        kwargs[name] = _read_member(path, zf, infos[f"{name}.npy"], name)
    return kwargs


def _expected_shape(name: str, shape: tuple, n: int, j: int) -> tuple:
    """The shape ``name`` must have in a result of ``n`` samples and ``j`` joints."""
    if name.startswith("joint_"):
        return (j,)
    cols = _COLUMNS.get(name)
    if cols is None:  # an array added later: per sample, at most MAX_COLUMNS columns
        if len(shape) == 2 and shape[1] <= MAX_COLUMNS:
            return (n, shape[1])
        return (n,)
    return (n, j if cols == "J" else cols)


def _header(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo, name: str):
    """(shape, dtype) of a .npy member from its header, its declared size checked."""
    if info.file_size > MAX_MEMBER_BYTES:
        raise ResultFileError(path, f"member {name!r} is larger than {MAX_MEMBER_BYTES} bytes")
    with zf.open(info) as f:
        shape, dtype, header_len = _parse_header(path, f, name)
    if dtype.kind not in "biuf":
        raise ResultFileError(path, f"member {name!r} is not numeric (dtype {dtype.str})")
    data = dtype.itemsize * math.prod(shape)
    if header_len + data != info.file_size:
        raise ResultFileError(
            path, f"member {name!r}: its header ({shape}) does not match its size in the archive"
        )
    return shape, dtype


def _parse_header(path: Path, f, name: str):
    fmt = np.lib.format
    try:
        version = fmt.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, _, dtype = fmt.read_array_header_2_0(f)
        else:
            raise ValueError(f"unsupported .npy version {version}")
    except (ValueError, TypeError, SyntaxError, OSError, EOFError) as exc:
        raise ResultFileError(path, f"member {name!r} is not a NumPy array ({exc})") from None
    return tuple(int(d) for d in shape), dtype, f.tell()


def _read_member(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo, name: str):
    """The array of a member whose size was checked; never unpickles."""
    try:
        with zf.open(info) as f:
            _, dtype, _ = _parse_header(path, f, name)
            if dtype.hasobject:
                raise ResultFileError(path, f"member {name!r} holds Python objects")
        with zf.open(info) as f:
            return np.lib.format.read_array(f, allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ResultFileError(path, f"member {name!r} is corrupt ({exc})") from None


# -- the metadata schema: the result class's own field types -------------------------


def _check_fields(
    path: Path, cls: type, data: object, where: str, exclude=frozenset(), build: bool = True
):
    """``cls`` built from JSON ``data`` (its constructor arguments if not ``build``), every
    field's type checked; ``exclude`` names fields stored elsewhere (the arrays)."""
    if not isinstance(data, dict):
        raise ResultFileError(path, f"{where} must be a JSON object")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if f.name not in exclude]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ResultFileError(path, f"{where}.{unknown[0]}: not a field of {cls.__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out = {}
    for name in names:
        if name not in data:
            if _has_default(fields[name]):  # a field added later: older files lack it
                continue
            raise ResultFileError(path, f"{where}.{name}: missing")
        out[name] = _value(path, hints[name], data[name], f"{where}.{name}")
    if build:
        try:
            return cls(**out)
        except GaitplanError as exc:
            raise ResultFileError(path, f"{where}: {exc}") from None
    return out


def _has_default(f: dataclasses.Field) -> bool:
    return f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING


def _value(path: Path, hint, value, where: str):
    """``value`` converted to the type ``hint``, or a ResultFileError naming ``where``."""
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)

    def bad(expected: str):
        return ResultFileError(path, f"{where} must be {expected}, not {json.dumps(value)[:40]}")

    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad("a number")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        if not isinstance(value, list):
            raise bad("a list")
        return tuple(_value(path, args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise bad("a JSON object")
        return {k: _value(path, args[1], v, f"{where}.{k}") for k, v in value.items()}
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        return _value(path, next(a for a in args if a is not type(None)), value, where)
    if dataclasses.is_dataclass(hint):
        return _check_fields(path, hint, value, where)
    return value  # a type the schema does not constrain further (JSON as stored)
