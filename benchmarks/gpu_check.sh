#!/usr/bin/env bash
# GPU check: on a CUDA machine with the project installed (README's install line; nothing more is
# installed here), print in bf16 and fp32 the paper profile's full Q inference (ours and the
# VPG-style loop), one training iteration (choose, env step, train step) and the wall time of 100
# training steps, with the env in this process and then in a worker process (its step overlapped
# with the next batch's targets). Not yet run on a GPU (none was lent so far), so its time there is
# unmeasured; the CPU dry run below takes about 2 minutes. Run from the repository root:
#
#   bash benchmarks/gpu_check.sh            # the paper profile on cuda
#   PROFILE=fast DEVICE=cpu STEPS=10 bash benchmarks/gpu_check.sh   # a quick dry run anywhere
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv/bin/python}
PROFILE=${PROFILE:-paper}
DEVICE=${DEVICE:-cuda}
STEPS=${STEPS:-100}
ITERATIONS=${ITERATIONS:-5}

"$PYTHON" - "$DEVICE" <<'EOF'
import sys, torch
device = sys.argv[1]
if device.startswith("cuda") and not torch.cuda.is_available():
    sys.exit("gpu_check: no CUDA device is visible to torch " + torch.__version__)
name = torch.cuda.get_device_name() if device.startswith("cuda") else "CPU"
print(f"gpu_check on {name}, torch {torch.__version__}", flush=True)
EOF
"$PYTHON" benchmarks/bench_qnet.py inference --profile "$PROFILE" --device "$DEVICE" --repeats 3 --chunks 4 16
for precision in bf16 fp32; do
  "$PYTHON" benchmarks/bench_iteration.py --profile "$PROFILE" --device "$DEVICE" --precision "$precision" \
    --iterations "$ITERATIONS" --warmup 2 --buffered 200 --learn-steps "$STEPS" --env-process
done
