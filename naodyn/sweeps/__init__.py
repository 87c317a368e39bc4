"""Parameter sweeps of the chain walk (``naodyn sweep SPEC.toml --out DIR``): the spec and its sampling (``spec``),
one chunk of walks → rows (``evaluate``), their CSV, chunk files and the one row check (``table``), where chunks
run — inline, a local Dask cluster or an existing one (``cluster``) — and who may join it (``security``), the rows
that come back with their spec's hash, checked (``received``), one run per folder (``lock``), the resumable run
(``run``) and its figure (``figure``)."""
