#!/usr/bin/env bash
# The same measurements on a GPU machine, in under 5 minutes. Usage (repository root):
#   bash benchmarks/gpu.sh            # writes benchmarks/results/<date>-gpu.json
# Where the JAX already installed sees a GPU (GPU images ship one and may have no network), this
# checkout runs on the machine's own packages; otherwise the package is installed with JAX's
# CUDA wheels. bench.py rewrites its file after every section, so a run stopped by the time cap
# keeps what it finished.
set -euo pipefail
cd "$(dirname "$0")/.."
if python3 -c 'import jax, sys; sys.exit(jax.devices()[0].platform != "gpu")' 2>/dev/null; then
  export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
else
  python3 -m pip install -q ".[test]" "jax[cuda12]"
fi
python3 - <<'PY'
import jax
print("jax", jax.__version__, "devices:", jax.devices())
assert jax.devices()[0].platform == "gpu", "no GPU visible to JAX"
PY
timeout 280 python3 benchmarks/bench.py \
  --only throughput,derivatives,limit,scaling,prespin,turbine,sub_batches \
  --sizes 1,512,4096,16384,65536 --precisions float32,float64 --repeats 2 \
  --sub-batches 4096,16384,all \
  --out "benchmarks/results/$(date +%F)-gpu.json"
