"""Where a study's results go: a Zarr store written chunk by chunk, then NetCDF or Parquet.

The results are an :class:`xarray.Dataset`: coordinates the swept options, one data
variable per quantity (with ``units`` and ``long_name``), and attributes the fixed
options (``set_<name>``), the package version, the command and the study's canonical
TOML (``study``).

Work always goes to a Zarr store: created whole (metadata and coordinates, the data
variables empty) under a temporary name and renamed into place, then filled one chunk
at a time by region writes aligned with the Zarr chunks.  The *chunk record* is a hidden
directory ``.NAME.chunks`` beside the store with one empty file per finished chunk,
created (atomically, by rename) only after all of the chunk's arrays were written.  A
chunk killed half-way has no record and is written again by the rerun, which therefore
ends with the same arrays, bit for bit, as an uninterrupted run.

For ``--format netcdf`` and ``parquet`` the work store is ``.NAME.work.zarr`` next to the
output; the output is written from it atomically when every chunk is done, and the work
store is removed.
"""

from __future__ import annotations

import base64
import contextlib
import os
import shutil
import tempfile
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from carving.io.budget import MEMORY_FRACTION, available_memory, gib
from carving.io.files import OutputError, atomic_save, check_output_path
from carving.model.errors import ResourceError
from carving.studies.points import TURN_DIM, Variable, variables
from carving.studies.study import Study

#: Output formats and the suffixes that choose them.
FORMATS = {"zarr": (".zarr",), "netcdf": (".nc", ".nc4"), "parquet": (".parquet",)}
#: The attribute holding the study's canonical TOML.
STUDY_ATTR = "study"
#: Memory to hold a whole Dataset while it is converted to NetCDF or Parquet, per byte
#: of its arrays (xarray's and pyarrow's copies).
CONVERT_MEMORY = 3


def output_format(path: str, given: str | None) -> str:
    """The format of ``path``: ``given``, else from its suffix (Zarr when none matches)."""
    if given is not None:
        if given not in FORMATS:
            raise OutputError("--format", f"must be one of {', '.join(FORMATS)}, got {given!r}")
        return given
    suffix = Path(path).suffix.lower()
    for name, suffixes in FORMATS.items():
        if suffix in suffixes:
            return name
    return "zarr"


@dataclass(frozen=True)
class Target:
    """Where a study goes: the output and its work store."""

    path: Path
    format: str

    @property
    def work(self) -> Path:
        """The Zarr store the chunks are written to."""
        if self.format == "zarr":
            return self.path
        return self.path.with_name(f".{self.path.name}.work.zarr")

    @property
    def record(self) -> Path:
        """The chunk record: ``.NAME.chunks`` beside the work store."""
        return self.work.with_name(f".{self.work.name.lstrip('.')}.chunks")


def check_target(path: str, fmt: str | None) -> Target:
    """Validate the output path before any work (its directory exists and is writable)."""
    text = os.fspath(path)
    if text.strip() == "-":  # a store is a directory or a binary file: never standard output
        raise OutputError("--out", "must be a store (.zarr, .nc, .parquet), not standard output")
    target = Target(Path(path), output_format(path, fmt))
    if target.format == "zarr":
        if not text.strip():
            raise OutputError("--out", "must be a store name, got an empty one")
        parent = target.path.parent if str(target.path.parent) else Path(".")
        if not parent.is_dir():
            raise OutputError("--out", f"must be in an existing directory, got {text!r}")
        if not os.access(parent, os.W_OK):
            raise OutputError("--out", f"must be in a writable directory, got {text!r}")
        if target.path.exists() and not target.path.is_dir():
            raise OutputError("--out", f"is a file, not a Zarr store, got {text!r}")
    else:
        check_output_path("--out", path, FORMATS[target.format])
    _check_derived_names(target, text)
    return target


def _check_derived_names(target: Target, text: str) -> None:
    """Refuse a name whose work files would not fit the file system: the chunk record
    ``.NAME.chunks`` and the staging directory ``.WORK.XXXXXXXX.tmp`` are longer than NAME."""
    parent = target.path.parent if str(target.path.parent) else Path(".")
    try:
        limit = int(os.pathconf(parent, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        limit = 255
    staging = f".{target.work.name}.XXXXXXXX.tmp"
    longest = max(len(os.fsencode(n)) for n in (target.record.name, staging))
    if longest > limit:
        room = limit - (longest - len(os.fsencode(target.path.name)))
        raise OutputError(
            "--out",
            f"name must be at most {room} bytes (its work files add to it; this file system "
            f"allows {limit}), got {len(os.fsencode(target.path.name))}: {text[:40]!r}...",
        )


# --- sizes ------------------------------------------------------------------------------------


def dataset_bytes(study: Study) -> int:
    """Bytes of the study's data variables, uncompressed."""
    per_point = 0
    for v in variables(study.compute):
        size = {"f8": 8, "bool": 1, "i2": 2}[v.dtype]
        per_point += size * (study.turns if v.per_turn else 1)
    return per_point * study.size


def check_resources(study: Study, target: Target) -> None:
    """Refuse a study whose results do not fit on the disk (or, for NetCDF and Parquet,
    in memory while they are written)."""
    need = dataset_bytes(study)
    disk = need * (1 if target.format == "zarr" else 2)
    parent = target.path.parent if str(target.path.parent) else Path(".")
    with contextlib.suppress(OSError):
        free = shutil.disk_usage(parent).free
        if disk > free:
            raise ResourceError(("--vary",), f"about {gib(disk)} of disk ({study.size} points)",
                                f"{gib(free)} free in {parent.resolve()}")  # fmt: skip
    if target.format != "zarr":
        have = available_memory()
        if have is not None and CONVERT_MEMORY * need > MEMORY_FRACTION * have:
            raise ResourceError(
                ("--vary",),
                f"about {gib(CONVERT_MEMORY * need)} of memory to write {target.format}",
                f"{gib(have)} available (a Zarr store needs only a chunk at a time)",
            )
    if study.n_chunks > 1_000_000:
        raise ResourceError(("--chunk-size",), f"{study.n_chunks} chunks", "1000000 allowed")


# --- the Dataset ------------------------------------------------------------------------------


def _dims(study: Study, v: Variable) -> tuple[str, ...]:
    return (*study.design.dims, TURN_DIM) if v.per_turn else study.design.dims


def _shape(study: Study, v: Variable) -> tuple[int, ...]:
    return (*study.design.shape, study.turns) if v.per_turn else study.design.shape


def _dtype(v: Variable) -> Any:
    return {"f8": np.float64, "bool": np.bool_, "i2": np.int16}[v.dtype]


def dataset_attrs(study: Study, command: str, version: str) -> dict[str, Any]:
    """The Dataset's attributes: fixed options, version, command and the study."""
    attrs: dict[str, Any] = {
        "title": f"carving sweep: {study.compute} over {', '.join(study.design.names)}",
        "compute": study.compute,
        "carving_version": version,
        "command": command,
        STUDY_ATTR: study.to_toml(),
    }
    for k, v in study.fixed.to_mapping().items():
        attrs[f"set_{k}"] = ("true" if v else "false") if isinstance(v, bool) else v
    return attrs


#: The ``_FillValue`` attribute of a float variable, as xarray encodes NaN for Zarr 3
#: (base64 of the little-endian bytes): the store reads back as xarray wrote it.
NAN_FILL_ATTR = base64.standard_b64encode(np.float64(np.nan).tobytes()).decode()


def _coordinates(study: Study) -> dict[str, tuple[tuple[str, ...], np.ndarray, dict[str, str]]]:
    """The Dataset's coordinates: name -> (dims, values, attributes)."""
    coords = {
        name: (dims, values, {"units": _option_unit(name), "long_name": _option_help(name)})
        for name, (dims, values) in study.design.coords().items()
    }
    if study.compute == "run":
        coords[TURN_DIM] = ((TURN_DIM,), np.arange(1, study.turns + 1),
                            {"units": "1", "long_name": "turn number"})  # fmt: skip
    return coords


def _write_template(path: str, study: Study, attrs: Mapping[str, Any]) -> None:
    """Write the empty Dataset of ``study`` into the new Zarr store ``path``: the
    coordinates with their values, the data variables' metadata (no chunk is written).

    It is the store xarray's ``Dataset.to_zarr(path, compute=False)`` writes for the
    Dataset of dask-backed data variables (tests/test_sweep_speed.py compares the two
    file by file), written through Zarr alone: xarray, pandas and dask took most of a
    second to import, and more to build the task graph that is never computed.  As in
    xarray's store, coordinates are chunked as Zarr chooses, every float has NaN as its
    fill value and a ``_FillValue`` attribute, the other types Zarr's default.
    """
    import zarr

    group = zarr.create_group(path, zarr_format=3, attributes=dict(attrs))
    coords = _coordinates(study)
    for name, (dims, values, coord_attrs) in coords.items():
        array = group.create_array(name, **_layout(values.shape, values.dtype, "auto", dims,
                                                   coord_attrs))  # fmt: skip
        array[...] = values
    for v in variables(study.compute):
        chunks = (*study.chunk_shape, study.turns) if v.per_turn else study.chunk_shape
        dims = _dims(study, v)
        # CF's "coordinates": the coordinates that are not dimensions (a sample's options
        # along ``point``), named on each variable they label, as xarray names them
        labels = sorted(c for c, (cdims, _, _) in coords.items()
                        if c not in cdims and set(cdims) <= set(dims))  # fmt: skip
        var_attrs = {**v.attrs(), "coordinates": " ".join(labels)} if labels else v.attrs()
        group.create_array(v.name, **_layout(_shape(study, v), np.dtype(_dtype(v)), chunks,
                                             dims, var_attrs))  # fmt: skip


def _layout(
    shape: tuple[int, ...], dtype: np.dtype, chunks: Any, dims: tuple[str, ...],
    attrs: Mapping[str, Any],
) -> dict[str, Any]:  # fmt: skip
    """The arguments of ``zarr.Group.create_array`` for one variable of the Dataset."""
    floating = dtype.kind == "f"
    return {
        "shape": shape,
        "dtype": dtype,
        "chunks": chunks,
        "fill_value": np.nan if floating else None,
        "attributes": {**attrs, "_FillValue": NAN_FILL_ATTR} if floating else dict(attrs),
        "dimension_names": dims,
    }


def _option_unit(name: str) -> str:
    from carving.model.spec_options import OPTION_BY_NAME

    opt = OPTION_BY_NAME.get(name)
    return (opt.unit or "1") if opt is not None else "1"


def _option_help(name: str) -> str:
    from carving.model.spec_options import OPTION_BY_NAME

    opt = OPTION_BY_NAME.get(name)
    return opt.help if opt is not None else "index of the sampled point"


def create_work_store(study: Study, target: Target, attrs: Mapping[str, Any]) -> None:
    """Create the work store whole under a temporary name and rename it into place."""
    parent = target.work.parent if str(target.work.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.work.name}.", suffix=".tmp", dir=parent))
    try:
        with warnings.catch_warnings():
            # a choice axis (root) is stored as fixed-length text, which Zarr 3 reads
            # back exactly but has not specified yet
            warnings.simplefilter("ignore")
            _write_template(str(tmp), study, attrs)
        # A new store has no chunk written: a record left beside it (its store deleted by
        # hand) would mark chunks done that hold nothing.
        shutil.rmtree(target.record, ignore_errors=True)
        target.record.mkdir()
        os.replace(tmp, target.work)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def stored_study(path: Path) -> str | None:
    """The canonical study TOML stored in a store or file (None if it holds none)."""
    try:
        if path.is_dir():
            import zarr

            group = zarr.open_group(str(path), mode="r")
            text = group.attrs.get(STUDY_ATTR)
        elif path.suffix.lower() in FORMATS["parquet"]:
            import pyarrow.parquet as pq

            meta = pq.read_schema(path).metadata or {}
            raw = meta.get(STUDY_ATTR.encode())
            text = raw.decode() if raw is not None else None
        else:
            import xarray as xr

            with xr.open_dataset(path) as ds:
                text = ds.attrs.get(STUDY_ATTR)
    except Exception:  # not a store of this package, or unreadable
        return None
    return text if isinstance(text, str) else None


def chunks_done(target: Target) -> set[int]:
    """The chunks the record says are finished."""
    try:
        return {int(p.name) for p in target.record.iterdir() if p.name.isdigit()}
    except FileNotFoundError:
        return set()


def write_chunk(study: Study, target: Target, chunk: int, values: Mapping[str, np.ndarray]) -> None:
    """Write the arrays of a chunk into its region, then record the chunk as done (a
    :class:`ChunkWriter` for one chunk)."""
    with ChunkWriter(study, target) as writer:
        writer.write(chunk, values)


#: One chunk's writes: variable name -> (region of the stored array, values shaped to it).
Writes = Mapping[str, tuple[tuple[slice, ...], np.ndarray]]


class ChunkWriter:
    """Writes the chunks of ``study`` into the work store of ``target`` and records each
    as done, the store's arrays opened once for all of them (a sweep's parent writes a
    chunk every second or so, and opening 17-odd arrays read and parsed their metadata
    each time).

    The arrays of a chunk are written together, through Zarr's asynchronous interface,
    on an event loop kept for the writer: one at a time, each of a chunk's arrays waits
    on its own file.  Inside a running event loop (a notebook) no other loop can run, and
    the arrays are written one after another through Zarr's synchronous interface.  The
    bytes written are the same either way.
    """

    def __init__(self, study: Study, target: Target) -> None:
        self.study = study
        self.target = target
        self._loop: Any = None  # the event loop of the asynchronous writes
        self._arrays: dict[str, Any] = {}  # arrays opened on that loop (zarr.AsyncArray)
        self._sync_arrays: dict[str, Any] = {}  # arrays opened for plain writes (zarr.Array)

    def __enter__(self) -> ChunkWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def write(self, chunk: int, values: Mapping[str, np.ndarray]) -> None:
        """Write the arrays of ``chunk`` into its region, then record it as done."""
        writes = self._writes(chunk, values)
        if _running_loop():
            self._write_one_by_one(writes)
        else:
            self._write_together(writes)
        mark = self.target.record / str(chunk)
        tmp = self.target.record / f".{chunk}.tmp"
        tmp.touch()
        os.replace(tmp, mark)

    def close(self) -> None:
        """Stop the event loop and its threads, as :func:`asyncio.run` ends its loop: the
        writes an interrupt left pending (their chunk is not recorded) are cancelled and
        awaited first, which would otherwise fail against the stopped threads and print
        their tracebacks."""
        import asyncio

        self._arrays = {}
        self._sync_arrays = {}
        if self._loop is None:
            return
        loop, self._loop = self._loop, None
        try:
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            if pending:  # (gathering nothing would make a future of another loop)
                loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.run_until_complete(loop.shutdown_default_executor())
        finally:
            loop.close()

    def _writes(self, chunk: int, values: Mapping[str, np.ndarray]) -> Writes:
        study = self.study
        region = study.chunk_region(chunk)
        block = tuple(s.stop - s.start for s in region)
        writes: dict[str, tuple[tuple[slice, ...], np.ndarray]] = {}
        for v in variables(study.compute):
            arr = values[v.name]
            if v.per_turn:
                writes[v.name] = ((*region, slice(None)), arr.reshape((*block, study.turns)))
            else:
                writes[v.name] = (region, arr.reshape(block))
        return writes

    def _write_together(self, writes: Writes) -> None:
        import asyncio

        if self._loop is None:
            self._loop = asyncio.new_event_loop()
            self._loop.set_exception_handler(_interrupts_told_once)
            self._arrays = self._loop.run_until_complete(_open_arrays(str(self.target.work)))
        self._loop.run_until_complete(_set_together(self._arrays, writes))

    def _write_one_by_one(self, writes: Writes) -> None:
        # Kept apart from the loop's arrays: a writer may write both ways (a chunk from
        # inside a running event loop, another from outside one).
        if not self._sync_arrays:
            import zarr

            group = zarr.open_group(str(self.target.work), mode="r+")
            self._sync_arrays = dict(group.arrays())
        for name, (region, arr) in writes.items():
            self._sync_arrays[name][region] = arr


def _interrupts_told_once(loop: Any, context: dict[str, Any]) -> None:
    """The writer's loop's handler of errors nobody awaited: a write cut by Ctrl-C or a
    signal (its chunk is not recorded, and the command tells of the interrupt in its one
    line), nor the writes then cancelled by :meth:`ChunkWriter.close`, is told again as
    a task's traceback; anything else is, as by default."""
    import asyncio

    told = (KeyboardInterrupt, SystemExit, asyncio.CancelledError)
    if not isinstance(context.get("exception"), told):
        loop.default_exception_handler(context)


def _running_loop() -> bool:
    """Whether this thread runs an event loop (as a notebook's does)."""
    import asyncio

    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return False
    return True


async def _set_together(arrays: Mapping[str, Any], writes: Writes) -> None:
    """Write each of ``writes`` into its array of ``arrays`` (zarr.AsyncArray), together."""
    import asyncio

    await asyncio.gather(*(arrays[k].setitem(region, arr) for k, (region, arr) in writes.items()))


async def _open_arrays(work: str) -> dict[str, Any]:
    """The arrays of the Zarr store ``work`` (zarr.AsyncArray), opened."""
    from zarr.api.asynchronous import open_group

    group = await open_group(work, mode="r+")
    return {name: array async for name, array in group.arrays()}


def open_results(path: str | os.PathLike[str]) -> Any:
    """The Dataset of a finished study's output (Zarr, NetCDF or Parquet)."""
    import xarray as xr

    p = Path(path)
    if p.is_dir():
        return xr.open_zarr(p, consolidated=False).load()
    if p.suffix.lower() in FORMATS["parquet"]:
        return _dataset_from_parquet(p)
    with xr.open_dataset(p) as ds:
        return ds.load()


def finish(study: Study, target: Target) -> None:
    """Write the output of a finished work store (NetCDF, Parquet) and remove the work."""
    if target.format == "zarr":
        return
    ds = open_results(target.work)
    if target.format == "netcdf":
        atomic_save(target.path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))
    else:
        atomic_save(target.path, lambda tmp: _write_parquet(ds, tmp))
    shutil.rmtree(target.work, ignore_errors=True)
    shutil.rmtree(target.record, ignore_errors=True)


def _write_parquet(ds: Any, path: str) -> None:
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    frame = ds.to_dataframe().reset_index()
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = {k.encode(): v.encode() if k == STUDY_ATTR else json.dumps(v).encode()
            for k, v in ds.attrs.items()}  # fmt: skip
    meta[b"carving_dims"] = json.dumps(list(ds.sizes)).encode()
    meta[b"carving_variables"] = json.dumps({k: dict(ds[k].attrs) for k in ds.data_vars}).encode()
    meta[b"carving_var_dims"] = json.dumps({k: list(ds[k].dims) for k in ds.data_vars}).encode()
    meta[b"carving_coords"] = json.dumps({k: dict(ds[k].attrs) for k in ds.coords}).encode()
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    pq.write_table(table, path)


def _dataset_from_parquet(path: Path) -> Any:
    """The Dataset of a Parquet file written by :func:`_write_parquet` (one row a point)."""
    import json

    import pyarrow.parquet as pq
    import xarray as xr

    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    dims = json.loads(meta[b"carving_dims"])
    var_attrs = json.loads(meta[b"carving_variables"])
    coord_attrs = json.loads(meta[b"carving_coords"])
    frame = table.to_pandas().set_index(dims)
    ds = xr.Dataset.from_dataframe(frame)
    # a row per point and turn repeats the per-point quantities along the turns
    for k, kdims in json.loads(meta[b"carving_var_dims"]).items():
        extra = [d for d in ds[k].dims if d not in kdims]
        if extra:
            ds[k] = ds[k].isel({d: 0 for d in extra}, drop=True)
    skip = {b"carving_dims", b"carving_variables", b"carving_coords", b"carving_var_dims",
            b"pandas"}  # fmt: skip
    ds.attrs = {
        k.decode(): v.decode() if k == STUDY_ATTR.encode() else json.loads(v)
        for k, v in meta.items()
        if k not in skip
    }
    for k, a in {**var_attrs, **coord_attrs}.items():
        if k in ds.variables:
            ds[k].attrs = a
    for k in ds.coords:
        if ds[k].dtype == object:  # text (a choice axis) comes back as Python objects
            ds.coords[k] = ds[k].astype(str)
    return ds.set_coords([k for k in coord_attrs if k in ds.data_vars])


def remove_store(target: Target) -> None:
    """Remove an existing output and work store of this package (``--overwrite``)."""
    for p in {target.path, target.work}:
        if p.is_dir():
            if stored_study(p) is None:
                raise OutputError("--out", f"{str(p)!r} is not a carving study store; not removed")
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
    shutil.rmtree(target.record, ignore_errors=True)
