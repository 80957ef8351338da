"""From results to the publication: ``report`` (REPRODUCTION.md), ``pipeline``
(executes the notebooks with papermill)."""
