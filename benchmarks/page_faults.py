"""Minor page faults and system time per iteration of a preset's run from scratch, in a
scratch directory: what glibc's handing freed memory back to the kernel costs a training run.
Run it once as it is and once with glibc's thresholds raised, and compare:

    PYTHONPATH=src python benchmarks/page_faults.py fig3 sg-pmm 30
    MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=1073741824 \\
        PYTHONPATH=src python benchmarks/page_faults.py fig3 sg-pmm 30
"""

from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from pathlib import Path


def main(preset: str, method: str, iterations: int) -> None:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import plan
    from startcurriculum.experiments.train import train

    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "run"
        (job,) = [j for j in plan(get_preset(preset), 1, 1, out) if j.method == method]
        out.mkdir(parents=True)
        job.config.save(out / "config.json")
        data = json.loads((out / "config.json").read_text())
        data["iterations"] = iterations
        before, start = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
        train(TrainConfig.from_dict(data), out, overwrite=True)
        after, wall = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter() - start
    print(
        f"{preset} {method}: {wall / iterations:.3f} s an iteration, "
        f"{(after.ru_minflt - before.ru_minflt) / iterations:.0f} minor faults and "
        f"{(after.ru_stime - before.ru_stime) / iterations * 1e3:.1f} ms system time an iteration"
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
