"""Readers of .rrd contents for the viz tests (rerun-sdk[catalog])."""
from __future__ import annotations

import numpy as np


def frame(store, entity, index="sim_time"):
    """One entity of a collected ChunkStore as a pandas frame (columns ``/entity:Arch:field``;
    each cell a list)."""
    return store.reader(index=index, contents=entity).to_pandas()


def scalars(store, entity):
    """(sim_time ns int64, values) of a Scalars entity."""
    df = frame(store, entity)
    col = f"{entity}:Scalars:scalars"
    df = df[df[col].notna()]
    t = df["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64)
    v = np.array([c[0] for c in df[col]], dtype=float)
    return t, v


def barchart(store, entity):
    """(abscissa, values) of a static BarChart (pandas can't take its union type: arrow)."""
    tb = store.reader(index=None, contents=entity).to_arrow_table()
    vals = tb.column(f"{entity}:BarChart:values").to_pylist()[0][0]["buffer"]
    absc = tb.column(f"{entity}:BarChart:abscissa").to_pylist()[0][0]["buffer"]
    return np.asarray(absc, float), np.asarray(vals, float)


def text_document(store, entity):
    tb = store.reader(index=None, contents=entity).to_arrow_table()
    return tb.column(f"{entity}:TextDocument:text").to_pylist()[0][0]
