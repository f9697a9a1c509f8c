#!/usr/bin/env bash
# Training throughput of every method on Bottleneck (paper settings, 1 seed), alone on core 0.
set -euo pipefail
for m in disco-dance diayn disdain smm aps lsd lsd-disco upside metra metra-disco; do
  discodance --cpus 0 bench --method "$m" --seeds 1 --chunks 2
done
