"""Experiments: the paper's evaluation, reproduced (issue 4).

Modules, lightest first (this package imports nothing heavy, so a worker process can set
its environment before numba is loaded):

- ``targets``: the benchmark's configuration and its per-target seeds;
- ``records``: one JSON record per target, and its validation;
- ``store``: the output folder (manifest, records, outputs), resumable and checked;
- ``worker``: what a worker process runs (observe, extract, score a batch of targets);
- ``runner``: local process pool or Dask cluster, records written as they arrive;
- ``summary``: counts and means beside the paper's numbers;
- ``figures``: Jaccard histogram, learning curves, confusion matrix, per-action recovery;
- ``discrimination``: Figure 2, same-tree vs different-tree distances per channel;
- ``snapshots``: Figure 4, the original swarm and the extracted one at chosen times.
"""
