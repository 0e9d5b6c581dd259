"""Running at scale: parameter sweeps on Dask (:mod:`~fpulib.scale.sweep`, with the grid and its cost model in
:mod:`~fpulib.scale.grid`, where it runs in :mod:`~fpulib.scale.cluster`, the zarr store and its lock in
:mod:`~fpulib.scale.stores`, the store read back, exported and rechecked in :mod:`~fpulib.scale.exports`),
their configuration files (:mod:`~fpulib.scale.config`) and the committed datasets in ``data/``
(:mod:`~fpulib.scale.datasets`: one netCDF format, written atomically, rechecked bit for bit).
Built on :mod:`fpulib.ensembles` and :mod:`fpulib.engine`.
"""
