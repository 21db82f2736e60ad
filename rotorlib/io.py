"""Saving and loading results: netCDF4 files (h5netcdf engine) with provenance.

:func:`save` writes atomically (temporary file in the same folder, fsync, ``os.replace``) so the
file at a path is always a complete result, and refuses to replace a result computed for other
parameters. :func:`open` (``open_dataset``) loads a result fully into memory and warns when it was
produced by another version of the code or of the environment lock.
"""

from __future__ import annotations

import builtins
import json
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from . import project

__all__ = ["save", "open", "open_dataset", "netcdf_safe"]

ENGINE = "h5netcdf"


# ------------------------------------------------------------------------------ netCDF safety
def _safe_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, np.ndarray) and value.ndim <= 1 and value.dtype.kind in "iuf":
            out[str(key)] = value
            continue
        if isinstance(value, np.ndarray) and value.dtype.kind == "b":
            out[str(key)] = value.astype(np.int8)
            continue
        safe = project._attr_value(value)
        if safe is not None:
            out[str(key)] = safe
    return out


def _safe_variable(var: xr.Variable) -> xr.Variable:
    var = var.copy(deep=False)
    var.attrs = _safe_attrs(dict(var.attrs))
    if var.dtype == object:
        flat = var.values.ravel()
        if flat.size and all(isinstance(v, str) for v in flat):
            var = var.copy(data=var.values.astype(str))
        elif flat.size and all(isinstance(v, (bool, np.bool_)) for v in flat):
            var = var.copy(data=var.values.astype(bool))
    elif var.dtype.kind == "T":  # numpy StringDType
        var = var.copy(data=var.values.astype(str))
    # bool arrays: xarray's CF coder writes them as int8 with attribute dtype="bool" and decodes
    # them back to bool on reading (tested in tests/test_io.py), so they are kept as they are.
    return var


def netcdf_safe(ds: xr.Dataset) -> xr.Dataset:
    """A copy of ``ds`` (data shared) that h5netcdf can write and read back unchanged.

    Attributes: None dropped, bool → int, dict/list/tuple → JSON, numpy scalars → Python
    numbers (numeric 1-d arrays kept, bool arrays → int8). Object-dtype string arrays → ``str``
    dtype (written as variable-length strings, read back as Python ``str``).
    """
    data_vars = {name: _safe_variable(var.variable) for name, var in ds.data_vars.items()}
    coords = {name: _safe_variable(var.variable.to_base_variable())
              for name, var in ds.coords.items()}
    out = xr.Dataset(data_vars=data_vars, coords=coords, attrs=_safe_attrs(dict(ds.attrs)))
    out.encoding = {k: v for k, v in ds.encoding.items() if k != "source"}
    return out


# ---------------------------------------------------------------------------------------- save
def _existing_attrs(path: Path) -> dict[str, Any] | None:
    return project._stored_attrs(path)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def save(ds: xr.Dataset, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``ds`` to ``path`` (netCDF4, h5netcdf engine) atomically, with provenance.

    Provenance attributes missing from ``ds.attrs`` are filled in from
    :func:`rotorlib.project.provenance` (the producer sets ``parameters``, ``method``, ...);
    ``notebook`` / ``cache_key`` come from ``ROTORLIB_NOTEBOOK`` / ``ROTORLIB_CACHE_KEY`` when set
    (the figure runner sets them). An existing file is replaced only if it is a rotorlib result
    for the same ``parameters`` or when ``overwrite=True``; otherwise FileExistsError.
    ``ds`` itself is not modified. Returns the path written.
    """
    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"save: expected an xarray.Dataset, got {type(ds).__name__}")
    path = Path(path)
    out = netcdf_safe(ds)
    for key, value in project.provenance().items():
        if key not in out.attrs:
            out.attrs[key] = value
    for key, env in project._ENV.items():
        if os.environ.get(env):
            out.attrs[key] = os.environ[env]

    if path.exists() and not overwrite:
        old = _existing_attrs(path)
        if old is None or "rotorlib_version" not in old or "parameters" not in old:
            raise FileExistsError(
                f"{path} exists and is not a rotorlib result (no provenance attributes); "
                f"remove it or call save(..., overwrite=True) to replace it")
        if not project._same_parameters(old["parameters"], json.loads(out.attrs["parameters"])):
            raise FileExistsError(
                f"{path} holds a result for parameters {old['parameters']}, not for "
                f"{out.attrs['parameters']}; save under another name (rotorlib.project.savename) "
                f"or call save(..., overwrite=True) to replace it")

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = project.temporary_sibling(path)
    try:
        out.to_netcdf(tmp, engine=ENGINE)
        with builtins.open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)
    return path


# ---------------------------------------------------------------------------------------- open
def open_dataset(path: str | os.PathLike, *, check: bool = True) -> xr.Dataset:
    """Load a result fully into memory (the file is closed afterwards).

    With ``check`` a UserWarning is emitted when the result's ``code_sha256`` or ``lock_sha256``
    differs from the current rotorlib source / environment.lock.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no result file at {path}")
    with xr.open_dataset(path, engine=ENGINE) as ds:
        ds = ds.load()
    ds.encoding["source"] = str(path)
    if check:
        stale = []
        code = ds.attrs.get("code_sha256")
        if code is not None and code != project.code_sha256():
            stale.append("rotorlib code (code_sha256)")
        lock = ds.attrs.get("lock_sha256")
        if lock is not None and lock != project.lock_sha256():
            stale.append("environment lock (lock_sha256)")
        if stale:
            warnings.warn(
                f"{path} was produced by a different {' and '.join(stale)} than the current one "
                f"(commit {ds.attrs.get('git_commit', 'unknown')}, created "
                f"{ds.attrs.get('created', '?')}); re-produce it if that matters",
                UserWarning, stacklevel=2)
    return ds


open = open_dataset  # noqa: A001 - public name rotorlib.io.open
