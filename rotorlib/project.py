"""Project layout, result naming and provenance (the DrWatson.jl workflow, in Python).

Paths
    :func:`projectdir`, :func:`datadir`, :func:`resultsdir` give :class:`pathlib.Path` objects
    below the project root: the folder holding ``pyproject.toml`` above this package.
    ``ROTORLIB_PROJECT_DIR`` overrides the root, ``ROTORLIB_RESULTS_DIR`` the results folder
    (tests and the notebook runner use it to redirect outputs).

Results
    :func:`savename` turns a parameter dict into a stable file name, :func:`dict_list` expands a
    parameter grid, :func:`produce_or_load` computes a Dataset once and loads it afterwards,
    :func:`collect_results` tabulates a folder of results.

Provenance
    :func:`provenance` returns the netCDF-safe attributes (str/int/float only) that
    :func:`rotorlib.io.save` writes into every result: version, git commit and dirty flag,
    parameters (canonical JSON), package versions, hashes of the rotorlib source and of
    ``environment.lock``.

Figures
    :func:`savefig` writes ``resultsdir("figures", name + ".png"/".pdf")`` atomically.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import itertools
import json
import math
import os
import secrets
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from ._version import __version__

__all__ = [
    "projectdir",
    "datadir",
    "resultsdir",
    "savename",
    "dict_list",
    "produce_or_load",
    "collect_results",
    "collect_results_dataset",
    "provenance",
    "canonical_json",
    "code_sha256",
    "lock_sha256",
    "file_sha256",
    "git_info",
    "savefig",
]

PACKAGE_DIR = Path(__file__).resolve().parent

#: packages whose versions are recorded in every result
TRACKED_PACKAGES = ("numpy", "scipy", "numba", "xarray", "h5netcdf", "h5py", "matplotlib",
                    "papermill", "dask", "distributed")

#: attribute keys that mark a file as written by rotorlib
PROVENANCE_KEYS = ("rotorlib_version", "git_commit", "git_dirty", "created", "parameters",
                   "packages", "code_sha256", "lock_sha256")


# --------------------------------------------------------------------------------------- paths
def _find_root() -> Path:
    env = os.environ.get("ROTORLIB_PROJECT_DIR")
    if env:
        return Path(env).expanduser().resolve()
    for start in (PACKAGE_DIR.parent, Path.cwd().resolve()):
        for folder in (start, *start.parents):
            if (folder / "pyproject.toml").is_file():
                return folder
    return Path.cwd().resolve()


def projectdir(*parts: str | os.PathLike) -> Path:
    """Path below the project root (``ROTORLIB_PROJECT_DIR`` overrides the root)."""
    return _find_root().joinpath(*parts)


def datadir(*parts: str | os.PathLike) -> Path:
    """Path below ``<project>/data``."""
    return projectdir("data", *parts)


def resultsdir(*parts: str | os.PathLike) -> Path:
    """Path below ``<project>/results`` (``ROTORLIB_RESULTS_DIR`` overrides the folder)."""
    env = os.environ.get("ROTORLIB_RESULTS_DIR")
    base = Path(env).expanduser().resolve() if env else projectdir("results")
    return base.joinpath(*parts)


# ------------------------------------------------------------------------------ canonical JSON
def to_builtin(obj: Any) -> Any:
    """Recursively convert numpy scalars/arrays, tuples, sets, paths and dataclasses to JSON types."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj)
    if isinstance(obj, Mapping):
        return {str(k): to_builtin(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_builtin(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted((to_builtin(v) for v in obj), key=repr)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_builtin(dataclasses.asdict(obj))
    # numpy (imported lazily: this module must stay cheap to import)
    tolist = getattr(obj, "tolist", None)
    if callable(tolist) and type(obj).__module__ == "numpy":
        return to_builtin(tolist())
    item = getattr(obj, "item", None)
    if callable(item) and type(obj).__module__ == "numpy":
        return to_builtin(item())
    if isinstance(obj, complex):
        return {"real": obj.real, "imag": obj.imag}
    return repr(obj)


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and compact separators; numpy values become Python builtins."""
    return json.dumps(to_builtin(obj), sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def _same_parameters(stored: Any, params: Any) -> bool:
    """Whether a stored ``parameters`` attribute (JSON text) describes ``params``."""
    if not isinstance(stored, str):
        return False
    try:
        return canonical_json(json.loads(stored)) == canonical_json(params)
    except ValueError:
        return False


# ------------------------------------------------------------------------------------ savename
def _is_scalar(v: Any) -> bool:
    if isinstance(v, (bool, int, float, str)):
        return True
    return type(v).__module__ == "numpy" and getattr(v, "ndim", None) == 0


def _format_value(v: Any) -> str:
    v = to_builtin(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return format(v, ".6g")
    s = str(v)
    return "".join("-" if (c in "/\\:*?\"<>|" or c.isspace()) else c for c in s)


def savename(params: Mapping[str, Any], suffix: str | None = "nc", *, prefix: str = "",
             max_length: int = 80) -> str:
    """Stable, readable file name for a parameter dict.

    ``savename({"omega": 1200.0, "n": 5}, prefix="runup")`` → ``"runup_n=5_omega=1200.nc"``.
    Keys are sorted; only scalar and string values appear (floats with 6 significant digits).
    A name longer than ``max_length`` (suffix included) is truncated and gets ``_`` plus the first
    8 hex digits of the sha256 of the full canonical JSON of ``params``, so distinct parameter
    sets keep distinct names.
    """
    parts = [f"{k}={_format_value(params[k])}" for k in sorted(params, key=str)
             if _is_scalar(params[k])]
    body = "_".join(parts)
    if prefix:
        body = f"{prefix}_{body}" if body else prefix
    ext = f".{suffix.lstrip('.')}" if suffix else ""
    digest = hashlib.sha256(canonical_json(params).encode()).hexdigest()[:8]
    if not body:
        body = digest
    if len(body) + len(ext) <= max_length:
        return body + ext
    keep = max_length - len(ext) - 9
    if keep < 1:
        raise ValueError(f"savename: max_length={max_length} is too small for suffix {ext!r}")
    return f"{body[:keep].rstrip('_')}_{digest}{ext}"


# ----------------------------------------------------------------------------------- dict_list
def dict_list(grid: Mapping[str, Any]) -> list[dict[str, Any]]:
    """All combinations of a parameter grid: list values are expanded, anything else is fixed.

    ``dict_list({"a": [1, 2], "b": "x"})`` → ``[{"a": 1, "b": "x"}, {"a": 2, "b": "x"}]``.
    A tuple is a single value. An empty list raises ValueError. Key order is kept, the last
    swept key varies fastest.
    """
    keys = list(grid)
    choices = []
    for k in keys:
        v = grid[k]
        if isinstance(v, list):
            if not v:
                raise ValueError(f"dict_list: parameter {k!r} has an empty list of values")
            choices.append(v)
        else:
            choices.append([v])
    return [dict(zip(keys, combo)) for combo in itertools.product(*choices)]


# ------------------------------------------------------------------------------------- hashing
def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def code_sha256() -> str:
    """sha256 over the rotorlib package's ``.py`` files, sorted by path relative to the package."""
    h = hashlib.sha256()
    files = sorted((p for p in PACKAGE_DIR.rglob("*.py") if "__pycache__" not in p.parts),
                   key=lambda p: p.relative_to(PACKAGE_DIR).as_posix())
    for p in files:
        h.update(p.relative_to(PACKAGE_DIR).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def lock_sha256() -> str:
    """sha256 of ``<project>/environment.lock``, ``"absent"`` when there is none."""
    lock = projectdir("environment.lock")
    return file_sha256(lock) if lock.is_file() else "absent"


@lru_cache(maxsize=1)
def _package_versions() -> str:
    from importlib import metadata

    versions = {}
    for name in TRACKED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return canonical_json(versions)


# ----------------------------------------------------------------------------------------- git
def _git(root: Path, *args: str) -> subprocess.CompletedProcess | None:
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0", LC_ALL="C")
    try:
        return subprocess.run(["git", "-C", str(root), *args], stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                              timeout=20, env=env, check=False)
    except (OSError, subprocess.SubprocessError):
        return None


def git_info(root: str | os.PathLike | None = None) -> tuple[str, int]:
    """``(commit, dirty)`` of the repository holding ``root`` (default: the project root).

    ``commit`` is the full hash of HEAD or ``"unknown"`` (no git, not a repository, no commit
    yet); ``dirty`` is 1 when tracked files differ from HEAD (staged or not), else 0. Computed at
    each call (two short git commands, no stderr output, no index lock taken).
    """
    root = Path(root) if root is not None else projectdir()
    head = _git(root, "rev-parse", "--verify", "--quiet", "HEAD")
    commit = head.stdout.strip() if head is not None and head.returncode == 0 else ""
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    dirty = int(bool(status is not None and status.returncode == 0 and status.stdout.strip()))
    return (commit or "unknown"), dirty


# ---------------------------------------------------------------------------------- provenance
def _attr_value(v: Any) -> str | int | float | None:
    """A netCDF-safe scalar attribute value (None means: leave out)."""
    v = to_builtin(v)
    if v is None:
        return None
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, (int, float, str)):
        return v
    return canonical_json(v)


def _relative_to_project(path: Path) -> str:
    path = Path(path).expanduser()
    resolved = path.resolve() if path.is_absolute() else (projectdir() / path).resolve()
    try:
        return resolved.relative_to(projectdir().resolve()).as_posix()
    except ValueError:
        return str(resolved)


def provenance(parameters: Mapping[str, Any] | None = None, *,
               rotor_file: str | os.PathLike | None = None, method: Any = None,
               extra: Mapping[str, Any] | None = None) -> dict[str, str | int | float]:
    """netCDF-safe provenance attributes (values are str, int or float only).

    Keys: ``rotorlib_version``, ``git_commit``, ``git_dirty`` (0/1), ``created`` (ISO 8601 UTC),
    ``parameters`` (canonical JSON), ``packages`` (JSON of versions), ``code_sha256``,
    ``lock_sha256``; with ``rotor_file``: ``rotor_file`` (relative to the project when inside it)
    and ``rotor_file_sha256``; with ``method``: ``method`` (repr) and ``method_settings`` (JSON of
    the dataclass fields, else the repr); ``extra`` items are added as given (made netCDF-safe).
    """
    commit, dirty = git_info()
    attrs: dict[str, str | int | float] = {
        "rotorlib_version": __version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "created": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "parameters": canonical_json(parameters if parameters is not None else {}),
        "packages": _package_versions(),
        "code_sha256": code_sha256(),
        "lock_sha256": lock_sha256(),
    }
    if rotor_file is not None:
        rp = Path(rotor_file).expanduser()
        absolute = rp if rp.is_absolute() else projectdir() / rp
        attrs["rotor_file"] = _relative_to_project(rp)
        attrs["rotor_file_sha256"] = file_sha256(absolute) if absolute.is_file() else "absent"
    if method is not None:
        attrs["method"] = repr(method)
        if dataclasses.is_dataclass(method) and not isinstance(method, type):
            attrs["method_settings"] = canonical_json(dataclasses.asdict(method))
        else:
            attrs["method_settings"] = repr(method)
    for key, value in (extra or {}).items():
        value = _attr_value(value)
        if value is not None:
            attrs[str(key)] = value
    return attrs


# ------------------------------------------------------------------------------ produce_or_load
def _stored_attrs(path: Path) -> dict[str, Any] | None:
    """Global attributes of a netCDF4 file without reading its data (None if unreadable)."""
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            return {k: f.attrs[k] for k in f.attrs}
    except Exception:  # noqa: BLE001 - anything unreadable is "not a rotorlib result"
        return None


def produce_or_load(function: Callable[[dict], Any], params: Mapping[str, Any],
                    path: str | os.PathLike, *, force: bool = False,
                    loader: Callable[[Path], Any] | None = None):
    """Load the result for ``params`` from ``path``, or produce and save it.

    When ``path`` holds a result whose ``parameters`` attribute equals ``params`` (canonical
    JSON), it is loaded (``loader(path)``, default :func:`rotorlib.io.open`) and
    ``(ds, False)`` is returned. Otherwise ``function(params)`` must return an
    :class:`xarray.Dataset`; it is saved atomically with provenance (``parameters`` = ``params``)
    and ``(ds, True)`` is returned. A file at ``path`` with other parameters raises
    :class:`FileExistsError` unless ``force=True`` (which also re-produces a matching file).
    ``path`` may be an existing folder: the file is then ``path / savename(params)``.
    """
    import xarray as xr

    from . import io as rio

    path = Path(path)
    if path.is_dir():
        path = path / savename(params)
    params = dict(params)
    if path.exists() and not force:
        attrs = _stored_attrs(path)
        stored = (attrs or {}).get("parameters")
        if _same_parameters(stored, params):
            ds = (loader or rio.open_dataset)(path)
            _restamp_for_pipeline(path, attrs or {}, ds)
            return ds, False
        raise FileExistsError(
            f"{path} holds a result for parameters {stored if stored is not None else '(none)'}, "
            f"not for {canonical_json(params)}; choose another path (e.g. savename(params)) or "
            f"pass force=True to replace it")
    ds = function(params)
    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"produce_or_load: {getattr(function, '__name__', function)!r} returned "
                        f"{type(ds).__name__}, expected an xarray.Dataset")
    ds = ds.copy()
    ds.attrs["parameters"] = canonical_json(params)
    for key, value in provenance(params).items():
        ds.attrs.setdefault(key, value)
    rio.save(ds, path, overwrite=force)
    for key in ("notebook", "cache_key"):
        if os.environ.get(_ENV[key]):
            ds.attrs[key] = os.environ[_ENV[key]]
    return ds, True


_ENV = {"notebook": "ROTORLIB_NOTEBOOK", "cache_key": "ROTORLIB_CACHE_KEY"}


def _restamp_for_pipeline(path: Path, attrs: Mapping[str, Any], ds) -> None:
    """Inside a pipeline run, mark a reused result of this notebook as used by this run.

    The figure runner skips a notebook only when all results it stamped carry the current cache
    key; a result that the notebook loaded (rather than re-produced) is rewritten atomically
    with the new ``cache_key``. Results stamped by another notebook, or by none (e.g. a study),
    are left alone.
    """
    notebook = os.environ.get("ROTORLIB_NOTEBOOK")
    key = os.environ.get("ROTORLIB_CACHE_KEY")
    if not notebook or not key:
        return
    if attrs.get("notebook") != notebook or attrs.get("cache_key") == key:
        return
    from . import io as rio

    rio.save(ds, path)  # same parameters: replaced atomically, notebook/cache_key from env
    ds.attrs["notebook"] = notebook
    ds.attrs["cache_key"] = key


# ------------------------------------------------------------------------------ collect_results
def _result_files(folder: Path, pattern: str) -> list[Path]:
    return sorted(p for p in Path(folder).glob(pattern) if p.is_file())


def collect_results(folder: str | os.PathLike, *, pattern: str = "*.nc",
                    dims: Iterable[str] | None = None):
    """Table (pandas DataFrame) of the results in ``folder``.

    One row per file matching ``pattern``: ``path``, the parameters (decoded from the
    ``parameters`` attribute) and every 0-d data variable (a variable named like a parameter
    gets the suffix ``_result``). With ``dims`` the rows are combined into an xarray Dataset
    instead, see :func:`collect_results_dataset`.
    """
    import pandas as pd
    import xarray as xr

    if dims is not None:
        return collect_results_dataset(folder, dims, pattern=pattern)
    rows = []
    for path in _result_files(Path(folder), pattern):
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            try:
                params = json.loads(ds.attrs.get("parameters", "{}"))
            except ValueError:
                params = {}
            row: dict[str, Any] = {"path": str(path)}
            row.update(params if isinstance(params, dict) else {})
            for name, var in ds.data_vars.items():
                if var.ndim == 0:
                    key = f"{name}_result" if name in row else str(name)
                    row[key] = var.values.item()
            rows.append(row)
    return pd.DataFrame(rows)


def collect_results_dataset(folder: str | os.PathLike, dims: Iterable[str], *,
                            pattern: str = "*.nc"):
    """Combine the scalar results of ``folder`` into a Dataset with one dimension per entry
    of ``dims`` (swept parameters). Other parameters that are the same in every file become
    attributes; the rest, and the scalar results, become data variables (NaN where a
    combination is missing). Two files for the same combination raise ValueError."""
    dims = list(dims)
    table = collect_results(folder, pattern=pattern)
    if table.empty:
        raise ValueError(f"collect_results_dataset: no results matching {pattern!r} in {folder}")
    missing = [d for d in dims if d not in table.columns]
    if missing:
        raise ValueError(f"collect_results_dataset: {missing} are not parameters of the results "
                         f"in {folder} (columns: {list(table.columns)})")
    duplicated = table.duplicated(subset=dims, keep=False)
    if duplicated.any():
        clash = table.loc[duplicated, ["path", *dims]].to_string(index=False)
        raise ValueError(f"collect_results_dataset: several results for the same {dims}:\n{clash}")
    fixed = {}
    for col in list(table.columns):
        if col in dims or col == "path":
            continue
        values = table[col]
        if values.map(_hashable).nunique(dropna=False) == 1:
            value = _attr_value(values.iloc[0])
            if value is not None:
                fixed[col] = value
            table = table.drop(columns=col)
    ds = table.set_index(dims).to_xarray()
    ds.attrs.update(fixed)
    return ds


def _hashable(v: Any) -> Any:
    return canonical_json(v) if isinstance(v, (list, dict)) else v


# ------------------------------------------------------------------------------------- savefig
def temporary_sibling(target: str | os.PathLike) -> Path:
    """A fresh hidden temporary path in the folder of ``target`` (``.NAME.tmp-PID-RANDOM``)."""
    target = Path(target)
    return target.with_name(f".{target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}")


def savefig(fig, name: str, *, dpi: int = 150, formats: Iterable[str] = ("png", "pdf")) -> list[Path]:
    """Save a Matplotlib figure as ``resultsdir("figures", name + ".png")`` and ``.pdf``.

    Each file is written to a temporary file in the same folder and moved into place, so a
    figure is never half written. Returns the paths written. Uses only ``fig.savefig``.
    """
    stem = str(name)
    for ext in formats:
        if stem.endswith("." + ext):
            stem = stem[: -len(ext) - 1]
    written = []
    for ext in formats:
        target = resultsdir("figures", f"{stem}.{ext}")
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = temporary_sibling(target)
        try:
            with open(tmp, "xb") as f:
                kwargs: dict[str, Any] = {"format": ext, "dpi": dpi}
                if ext == "pdf":
                    kwargs["metadata"] = {"CreationDate": None}
                fig.savefig(f, **kwargs)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(target)
    return written
