"""`afvsc report`: the paper's figures and RMS tables from a folder of run folders.

runs (find, load, check) -> tables (pure) -> figures (matplotlib, Agg) -> index (pure);
build ties them together and writes the files.
"""
