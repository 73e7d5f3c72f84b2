#!/usr/bin/env python
"""A sweep too large for memory, streamed to NetCDF (issue 13, deliverable 2): 10,001 stiffnesses
(0–1000 N·m/rad) × 1,000 cycle samples of the default study, written chunk by chunk by
``exotendon.study.files.write_sweep_chunks(path, SweepChunks(..., max_cells=2**21))``, then read
back lazily. Run it under ``/usr/bin/time -v`` for the maximum resident set size (target: within
4 GB; the file is ~4.8 GB).

The calibration is the default one of the built-in cycle resampled to 1,000 samples
(``load_gait().resample(1000)``).

Usage: /usr/bin/time -v python scripts/stream_large_sweep.py [static_optimization|seed] [OUT.nc]
(default: static_optimization, ./stream_<mode>.nc; an existing file is refused).
"""

import sys
import time
from pathlib import Path

import numpy as np


def main() -> int:
    from exotendon.calibration import calibrate
    from exotendon.gait import load_gait
    from exotendon.stiffness_sweep import SweepChunks
    from exotendon.study.files import write_sweep_chunks

    mode = sys.argv[1] if len(sys.argv) > 1 else "static_optimization"
    path = Path(sys.argv[2] if len(sys.argv) > 2 else f"stream_{mode}.nc")
    if path.exists():
        print(f"{path}: exists; expected a new file", file=sys.stderr)
        return 2
    start = time.time()
    calibration = calibrate(load_gait().resample(1000))
    print(f"calibrated in {time.time() - start:.1f} s; {calibration.gait.n_samples} samples", flush=True)
    grid = np.linspace(0.0, 1000.0, 10_001)
    start = time.time()
    write_sweep_chunks(path, SweepChunks(calibration, stiffness=grid, redistribution=mode, max_cells=2**21))
    print(f"streamed in {time.time() - start:.1f} s -> {path} ({path.stat().st_size / 1e9:.2f} GB)", flush=True)
    import xarray as xr

    with xr.open_dataset(path) as ds:
        finite = bool(np.isfinite(ds["metabolic_energy"].values).all())
        print(f"read back lazily: {dict(ds.sizes)}; every metabolic energy finite: {finite}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
