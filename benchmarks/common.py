"""Shared helpers of the benchmark scripts: timing and result files."""

from __future__ import annotations

import platform
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def time_calls(fn, repeats: int, warmup: int = 3) -> np.ndarray:
    """Wall times [s] of ``repeats`` calls of fn() after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def machine_line() -> str:
    return (f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.processor() or platform.machine()}, "
            f"Python {platform.python_version()}")


def write_result(area: str, title: str, body: str) -> Path:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{area}.md"
    path.write_text(f"## {title}\n\nMeasured {machine_line()}.\n\n{body.strip()}\n")
    print(path.read_text())
    return path
