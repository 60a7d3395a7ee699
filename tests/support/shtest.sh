# Helpers shared by the shell-driven CLI tests (tests/test_*.sh); source after setting
# nothing. Each check counts a pass or prints one FAIL line; `finish` prints the tally
# and returns non-zero when anything failed.
fails=0
pass=0
check() { # check DESCRIPTION EXPECTED_RC ACTUAL_RC
    if [ "$2" -eq "$3" ]; then pass=$((pass + 1)); else echo "FAIL: $1 (exit $3, expected $2)"; fails=$((fails + 1)); fi
}
contains() { # contains DESCRIPTION HAYSTACK NEEDLE
    case "$2" in *"$3"*) pass=$((pass + 1)) ;; *) echo "FAIL: $1: output lacks '$3'"; echo "$2" | head -20; fails=$((fails + 1)) ;; esac
}
lacks() { # lacks DESCRIPTION HAYSTACK NEEDLE
    case "$2" in *"$3"*) echo "FAIL: $1: output has '$3'"; fails=$((fails + 1)) ;; *) pass=$((pass + 1)) ;; esac
}
finish() {
    echo "$pass passed, $fails failed"
    [ "$fails" -eq 0 ]
}
