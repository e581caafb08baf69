"""A copy of a saved model that loads in fp32 (issue 28's control: the shipped model, saved with
precision "auto", would resolve to bf16 on a CPU with AVX512-BF16 or AMX):
``.venv/bin/python docs/results/pilot_gain/fp32_copy.py MODEL.zip OUT.zip``; the run.json beside
MODEL is copied beside OUT."""

from __future__ import annotations

import json
import os
import shutil
import sys
import zipfile


def fp32_copy(model: str, output: str) -> None:
    os.makedirs(os.path.dirname(output) or ".", exist_ok=True)
    with zipfile.ZipFile(model) as source, zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as copy:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "data":
                saved = json.loads(data)
                saved["policy_kwargs"] = {**saved["policy_kwargs"], "precision": "fp32"}
                data = json.dumps(saved, indent=4).encode()
            copy.writestr(item, data)
    run = os.path.join(os.path.dirname(model), "run.json")
    if os.path.isfile(run):
        shutil.copy(run, os.path.join(os.path.dirname(output), "run.json"))


if __name__ == "__main__":
    fp32_copy(sys.argv[1], sys.argv[2])
