#!/usr/bin/env bash
# The whole suite, as `./rig test` (and CI) runs it, inside the built environment:
#   1. everything but the real-time tests, on WORKERS pytest-xdist workers (each its own ROS
#      domain: tests/support/domains.py), test by test, but a module whose tests share a
#      bring-up on one worker (--dist loadgroup; the groups: tests/conftest.py). Three on two
#      cores: a third worker fills the time the other two wait on processes and discovery
#      (the parallel part 581 -> 493 s on a clean clone, together with shorter stops after
#      a lost node; the CPU is then ~93 % used, so a fourth would not help);
#   2. the real-time tests alone, one at a time (their verdicts count deadline misses, which a
#      second worker beside them would cause);
#   3. the 20 slowest tests of both, from their JUnit reports (kept in ros2_ws/log/tests/).
# Exit code: the first phase that failed (both always run).
set -uo pipefail
workers="${1:-3}"
out="ros2_ws/log/tests"
mkdir -p "$out"
t0=$SECONDS
python -m pytest -n "$workers" --dist loadgroup -m "not realtime" --junitxml="$out/parallel.xml" -o junit_family=xunit1
first=$?
t1=$SECONDS
# Only the files that mark a test real-time are collected again (the whole suite's collection
# costs ~8 s; a marker set any other way than pytest.mark.realtime would be missed here).
mapfile -t realtime_files < <(grep -rl --include='test_*.py' 'mark\.realtime' tests)
python -m pytest -m realtime --junitxml="$out/realtime.xml" -o junit_family=xunit1 "${realtime_files[@]}"
second=$?
echo "[rig] suite: parallel part $((t1 - t0)) s on $workers workers, real-time part $((SECONDS - t1)) s, total $((SECONDS - t0)) s" >&2
python tests/support/slowest.py "$out/parallel.xml" "$out/realtime.xml" --top 20
if [[ $first -ne 0 ]]; then exit "$first"; fi
# pytest exits 5 when no test is selected: no real-time test is not a failure.
if [[ $second -ne 0 && $second -ne 5 ]]; then exit "$second"; fi
exit 0
