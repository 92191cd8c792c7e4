"""Sweeps: definitions (TOML), samplers and correlated sampling, model adapters, local and
Dask execution into Parquet databases, and Sobol' sensitivity. See docs/sweeps.md."""


def run_sweep(definition_path, out_dir, workers=1, scheduler=None, resume=False, progress=True):
    """Run a sweep definition into a database directory; see :func:`trunklab.sweeps.runner.run_sweep`."""
    from trunklab.sweeps.runner import run_sweep as _run

    return _run(definition_path, out_dir, workers=workers, scheduler=scheduler, resume=resume,
                progress=progress)


__all__ = ["run_sweep"]
