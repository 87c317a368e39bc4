"""The base of every file naodyn writes or reads: the atomic writers (:mod:`naodyn.fileio.outputs`: every file and
folder whole or not at all) and the bounded, safe readers (:mod:`naodyn.fileio.files`: ``.npz`` arrays without
pickles, text lines), used by the models, the sweeps, the walk result, the exports, the figures and the jobs."""
