#!/bin/bash
# Runs a sweep on a Kubernetes cluster: the results claim, the Indexed Job,
# a wait that ends when the Job completes or fails (`kubectl wait` on one
# condition alone waits out its timeout on the other), then the merge.
#   deploy/kubernetes/run.sh [TIMEOUT]   (default 24h)
set -euo pipefail
here=$(dirname "$0")
timeout=${1:-24h}
kubectl apply -f "$here/results-pvc.yaml"
kubectl apply -f "$here/sweep-job.yaml"
kubectl wait --for=condition=complete --timeout="$timeout" job/cranetwin-sweep &
complete=$!
kubectl wait --for=condition=failed --timeout="$timeout" job/cranetwin-sweep &
failed=$!
# the first wait to end decides
if wait -n "$complete" "$failed" && ! kill -0 "$complete" 2>/dev/null; then
  kill "$failed" 2>/dev/null || true
  kubectl apply -f "$here/merge-job.yaml"
  kubectl wait --for=condition=complete --timeout=30m job/cranetwin-sweep-merge
  echo "merged: results.csv and the operability plots are on the claim cranetwin-results"
else
  kill "$complete" 2>/dev/null || true
  echo "the sweep Job failed (or timed out): kubectl describe job/cranetwin-sweep;" \
       "rerun it (finished cases are kept) and merge" >&2
  exit 1
fi
