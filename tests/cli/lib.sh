# Shared by the command-line test scripts (tests/cli/*.sh, tests/*/*_cli_test.sh):
# source it after `set -u` (not `set -e`: a check's command is expected to
# fail sometimes). It gives
#   $dir                               a scratch directory, removed on exit;
#   check NAME EXIT TEXT COMMAND...    COMMAND exits EXIT and its stdout +
#                                      stderr contain TEXT (fixed string;
#                                      "" matches anything);
#   expect NAME COMMAND...             COMMAND succeeds (a test, a grep, ...);
#   lines NAME COUNT COMMAND...        COMMAND writes COUNT lines to stderr;
#   finish                             exit 1 if a check failed, else 0.
# Each check prints `ok   NAME` or `FAIL NAME...` (with the first lines of
# the command's output) and counts the failures; every check runs, so one
# log shows all of them.

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failures=0

check() {  # check NAME EXPECTED_EXIT EXPECTED_TEXT COMMAND...
  local name=$1 want_rc=$2 want_text=$3; shift 3
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" -ne "$want_rc" ] || ! grep -qF -- "$want_text" <<<"$out"; then
    echo "FAIL $name: exit $rc (want $want_rc), output:"; echo "$out" | head -8; failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}

expect() {  # expect NAME TEST...
  local name=$1; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; failures=$((failures + 1)); fi
}

lines() {  # lines NAME EXPECTED_COUNT COMMAND...: the number of stderr lines
  local name=$1 want=$2; shift 2
  local n
  n=$("$@" 2>&1 >/dev/null | wc -l)
  if [ "$n" -ne "$want" ]; then echo "FAIL $name: $n stderr lines (want $want)"; failures=$((failures + 1)); else echo "ok   $name"; fi
}

finish() {
  if [ "$failures" -ne 0 ]; then echo "$failures check(s) failed"; exit 1; fi
  echo "all checks passed"
  exit 0
}
