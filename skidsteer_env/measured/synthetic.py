"""Measured tests made from model runs: a recording resampled at another (uneven) rate, with
measurement noise, dropouts and a subset of its channels, for testing the workflow against a
known truth."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from skidsteer_env.io import atomic_path, write_csv
from skidsteer_env.measured.spec import SIGNALS_FILE, TEST_FILE, MeasuredTest
from skidsteer_env.runfile.commands import COMMAND_CHANNELS, EXACT_COLUMNS


def degrade(
    test: MeasuredTest,
    out: Path,
    rate_hz: float,
    noise: float,
    dropout: float = 0.0,
    jitter: float = 0.0,
    channels: Sequence[str] | None = None,
    seed: int = 0,
) -> dict[str, float]:
    """Write ``test`` resampled at ``rate_hz`` (sample spacing jittered by +-``jitter`` of a
    period), each channel with Gaussian noise of ``noise`` times its standard deviation and a
    share ``dropout`` of its samples missing, keeping only ``channels`` (default all) and the
    commands exactly; return the noise sigma added to each channel (its unit)."""
    rng = np.random.default_rng(seed)
    t0, t1 = float(test.time[0]), float(test.time[-1])
    step = 1.0 / rate_hz
    times = (
        np.arange(t0, t1, step)
        + rng.uniform(-jitter, jitter, int(np.ceil((t1 - t0) / step)))[
            : len(np.arange(t0, t1, step))
        ]
        * step
    )
    times = np.clip(np.sort(times), t0, t1)
    times = times[np.concatenate([[True], np.diff(times) > 1e-9])]
    names = [c for c in (channels or test.channels()) if c in test.columns]
    cols: dict[str, np.ndarray] = {"time_s": times}
    sigma = {}
    for name in names:
        v = test.columns[name]
        ok = np.isfinite(v)
        clean = np.interp(times, test.time[ok], v[ok])
        sigma[name] = float(noise * np.std(v[ok]))
        noisy = clean + rng.normal(0.0, sigma[name], len(times))
        noisy[rng.random(len(times)) < dropout] = np.nan
        cols[name] = noisy
    # the commands keep their exact change samples (a controller's log)
    command_cols = {c: test.columns[c] for c in COMMAND_CHANNELS if c in test.columns}
    if command_cols:
        from skidsteer_env.runfile.record import merge_commands

        ok = np.isfinite(np.column_stack(list(command_cols.values()))).any(axis=1)
        cmd = {"time_s": test.time[ok]} | {c: v[ok] for c, v in command_cols.items()}
        cols = merge_commands(cols, cmd)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / SIGNALS_FILE, cols, exact=EXACT_COLUMNS)
    spec = test.spec.model_dump(mode="json", exclude_none=True)
    if test.spec.vehicle.endswith((".yaml", ".yml")):
        spec["vehicle"] = test.vehicle_ref()
    spec["duration_s"] = float(test.duration)
    with atomic_path(out / TEST_FILE) as tmp:
        tmp.write_text(yaml.safe_dump(spec, sort_keys=False))
    return sigma
