#!/bin/sh
# Prints the API key token ("<16 hex id>.<hex secret>", storage/src/sqlite_api_keys.cc)
# found in the output of `magcal-server keys create` on stdin; exits 1 if there is none.
token=$(grep -o -E '[0-9a-f]{16}\.[0-9a-f]{32,}' | head -n 1)
[ -n "$token" ] || { echo "key-token: no API key token in the input" >&2; exit 1; }
printf '%s\n' "$token"
