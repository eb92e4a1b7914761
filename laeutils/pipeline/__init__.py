"""The pipeline's tools: the pool and its jobs, DVC's queue, the notebooks' runner and kernel, status, verify,
the HTML pages and DVC's plots. They may import any layer; no layer imports them but the notebooks' preamble."""
