"""The fixed costs of a local sweep (issue 9, target d): the work store written through
Zarr alone, the pool's workers started while it is written, the last chunks shared.

Each test compares the new way with a reference it does not share code with (xarray's
own writing of the Dataset, a chunk computed whole, a run without the pool) or checks
what a user sees (one line, no process or temporary file left behind).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from carving.model.spec_options import OPTION_BY_NAME
from carving.studies.points import TURN_DIM, variables
from carving.studies.runner import prepare
from carving.studies.sensitivity import parse_bounds, sensitivity_study
from carving.studies.stores import create_work_store, dataset_attrs
from carving.studies.study import Study, study_from_options


def _store_files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


# --- the work store ------------------------------------------------------------------------------


def _xarray_template(study: Study, attrs: dict[str, Any]) -> xr.Dataset:
    """The Dataset a work store holds before any chunk, built as xarray users build one:
    coordinates with units and long names, data variables of dask arrays full of their
    missing value, chunked as the study's chunks."""
    import dask.array as da

    def described(name: str) -> dict[str, str]:
        opt = OPTION_BY_NAME.get(name)
        if opt is None:
            return {"units": "1", "long_name": "index of the sampled point"}
        return {"units": opt.unit or "1", "long_name": opt.help}

    coords = {name: xr.Variable(dims, values, described(name))
              for name, (dims, values) in study.design.coords().items()}  # fmt: skip
    if study.compute == "run":
        coords[TURN_DIM] = xr.Variable((TURN_DIM,), np.arange(1, study.turns + 1),
                                       {"units": "1", "long_name": "turn number"})  # fmt: skip
    data = {}
    for v in variables(study.compute):
        dims = (*study.design.dims, TURN_DIM) if v.per_turn else study.design.dims
        shape = (*study.design.shape, study.turns) if v.per_turn else study.design.shape
        chunks = (*study.chunk_shape, study.turns) if v.per_turn else study.chunk_shape
        dtype = {"f8": np.float64, "bool": np.bool_, "i2": np.int16}[v.dtype]
        data[v.name] = xr.Variable(dims, da.full(shape, v.missing, dtype=dtype, chunks=chunks),
                                   v.attrs())  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _xarray_store(study: Study, attrs: dict[str, Any], path: Path) -> None:
    """The work store as ``Dataset.to_zarr(compute=False)`` writes it."""
    encoding = {}
    for v in variables(study.compute):
        chunks = (*study.chunk_shape, study.turns) if v.per_turn else study.chunk_shape
        encoding[v.name] = {"chunks": chunks, "fill_value": np.nan if v.dtype == "f8" else None}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fixed-length text (a choice axis) in Zarr 3
        _xarray_template(study, attrs).to_zarr(path, mode="w", compute=False, encoding=encoding,
                                               consolidated=False)  # fmt: skip


STUDIES = {
    "asymptotic grid": (["slope=6:14:31", "mu=0.03:0.09:29"], [], "asymptotic", None),
    "text, whole-number and boolean axes": (
        ["root=physical,squared", "turns=2,3", "ski_bending=false,true", "slope=8:12:3"],
        ["K=0.03", "mu=0.05"],
        "last-turn",
        2,
    ),
    "turn dimension": (["slope=8,12", "v0_kmh=30:40:3"], ["turns=3"], "run", None),
    "critical": (["mu=0.04,0.06"], [], "critical", None),
    "three axes, partial chunks": (
        ["slope=6:14:9", "mu=0.03:0.09:7", "K=0.03,0.035"],
        [],
        "asymptotic",
        20,
    ),
}


@pytest.mark.parametrize("name", [*STUDIES, "sensitivity sample"])
def test_the_work_store_has_the_files_xarray_writes_for_its_dataset(tmp_path, name):
    """Written through Zarr alone, the empty work store is the one xarray writes for the
    Dataset it describes: every file (metadata and coordinates) the same, byte for byte."""
    if name == "sensitivity sample":  # a sample: options as coordinates along `point`
        bounds = [parse_bounds("slope=8:14"), parse_bounds("mu=0.02:0.1")]
        study = sensitivity_study(bounds, ["turns=1"], "last-turn", 8)
    else:
        study = study_from_options(*STUDIES[name])
    attrs = dataset_attrs(study, "carving sweep --vary ...", "1.2.3")
    target = prepare(study, str(tmp_path / "ours.zarr"), None, overwrite=False)
    create_work_store(study, target, attrs)
    _xarray_store(study, attrs, tmp_path / "xarray.zarr")
    ours, theirs = _store_files(target.work), _store_files(tmp_path / "xarray.zarr")
    assert ours.keys() == theirs.keys()
    assert any("/c/" in k for k in ours)  # the coordinates' values are among the files
    for k in ours:
        assert ours[k] == theirs[k], k
    if name == "sensitivity sample":
        assert b'"coordinates": "mu slope"' in ours["v_end/zarr.json"]
