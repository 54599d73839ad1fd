"""How a design runs: JAX's runtime (devices, precision, the compilation cache), the run options,
jitted and vmapped batches, uncertainty draws, sweeps into parquet datasets, engines and stores."""
