"""Robustness campaigns: the campaign file and each run's draw (draws), chunks of runs as
batches on Dask (engine), what the rows say (analysis), and the report with its figures and
the worst runs as replayable scenarios (report, figures).
"""
