#!/usr/bin/env bash
# The two streams of `make test` at once (docs/testing.md): the tests that keep time run
# one at a time at the normal priority, while the others run on both cores at the lowest
# CPU and I/O priority (nice 19, the idle I/O class), taking only the CPU the timed tests
# leave. The untimed tests' output is kept in LOG and printed when they end. Exits
# non-zero when either stream fails.
#
#   tools/test_phases.sh PYTEST LOG
set -u
pytest=$1
log=$2
mkdir -p "$(dirname "$log")"
lowest=(nice -n 19)
if ionice -c 3 true 2>/dev/null; then lowest+=(ionice -c 3); fi
echo "the tests that keep no time run on both cores at the lowest priority meanwhile; their output: $log"
MPLBACKEND=Agg "${lowest[@]}" "$pytest" -q -m "not examples and not alone" -n 2 \
  --dist loadfile --durations=15 >"$log" 2>&1 &
untimed=$!
trap 'kill -INT "$untimed" 2>/dev/null; wait "$untimed"; exit 130' INT TERM
MPLBACKEND=Agg "$pytest" -q -m "alone and not examples" --durations=15
timed=$?
if kill -0 "$untimed" 2>/dev/null; then
  echo "the tests that keep time are done; waiting for the others ($log)"
fi
wait "$untimed"
both=$?
trap - INT TERM
cat "$log"
if [ "$timed" -ne 0 ] || [ "$both" -ne 0 ]; then
  echo "make test: the tests that keep time exited $timed, the others $both" >&2
  exit 1
fi
