# Shared by cli_test.sh and cli_input_test.sh (sourced; T must be set): counters and the
# one check of a refused input.
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# expect_error NAME OUTPUT WANT CMD...: exit code 2; exactly one 'flexvi: error:' line on
# stderr, last (progress lines may precede it), at most 400 bytes, holding the text WANT
# (so that a case refused for another reason, such as a missing --pattern, fails); no raw
# library text; OUTPUT (a file or folder, "" for none) does not exist afterwards.
expect_error() {
  local name=$1 out=$2 want=$3
  shift 3
  "$@" >"$T/stdout" 2>"$T/stderr"
  local rc=$?
  if [ "$rc" -ne 2 ]; then bad "$name: exit code $rc, want 2"; head -c 400 "$T/stderr"; return; fi
  if [ "$(grep -c 'error' "$T/stderr")" -ne 1 ] || ! tail -1 "$T/stderr" | grep -q '^flexvi: error: '; then
    bad "$name: want exactly one 'flexvi: error:' line, last"; head -c 600 "$T/stderr"; return
  fi
  local message
  message=$(tail -1 "$T/stderr")
  if [ -n "${FLEXVI_CLI_LOG:-}" ]; then printf '%s\t%s\n' "$name" "$message" >>"$FLEXVI_CLI_LOG"; fi
  if [ "${#message}" -gt 400 ]; then bad "$name: the message is ${#message} bytes"; return; fi
  if ! grep -qF -- "$want" <<<"$message"; then bad "$name: the message does not say '$want': $message"; return; fi
  if grep -qE 'json\.exception|OpenCV\(|cv::|Assertion|terminate|what\(\)' "$T/stderr"; then
    bad "$name: raw library text: $(cat "$T/stderr")"; return
  fi
  if [ -n "$out" ] && [ -e "$out" ]; then bad "$name: wrote $out"; return; fi
  ok
}
