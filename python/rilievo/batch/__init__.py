"""A catalogue of models in one command: `rilievo-batch IN OUT [options]` makes every mesh under
IN into a relief in OUT, on a local Dask cluster or on a scheduler's (docs/batch.md). It needs the
`batch` extra (`pip install 'rilievo[batch]'`: Dask distributed, Pillow, tqdm); `import rilievo`
alone never imports it.

From Python, on a Dask client of your own::

    from rilievo.batch import command, models, run
    job = command.job_from(command.parser().parse_args(["meshes", "reliefs", "--alpha", "0.3", "--preview"]))
    totals = run.run(client, job, models.find_models(job.source, job.target))   # totals, a row per model
"""
