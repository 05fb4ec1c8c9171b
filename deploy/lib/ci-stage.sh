# Sourced by deploy/test.sh, deploy/container-smoke.sh and .ci/run: timing lines per stage.
# stage NAME CMD [ARG...]: runs CMD, then prints one timing line
#   == stage NAME: N s            (or: N s, FAILED with exit code K)
# and, when MAGCAL_STAGE_LOG names a file, appends the same line there, so that
# .ci/run can print every stage of a CI run together at the end. Returns CMD's code.
stage() {
  local name=$1 start=$SECONDS rc=0
  shift
  echo "== stage $name: started at $(date -u +%H:%M:%S)"
  "$@" || rc=$?
  local line
  line=$(printf '%-18s %5d s' "$name" $((SECONDS - start)))
  [[ $rc -eq 0 ]] || line+=", FAILED with exit code $rc"
  echo "== stage $line"
  if [[ -n ${MAGCAL_STAGE_LOG:-} ]]; then echo "$line" >>"$MAGCAL_STAGE_LOG"; fi
  return "$rc"
}

# stage_record NAME SECONDS: the timing line of a stage timed by its script itself.
stage_record() {
  local line
  line=$(printf '%-18s %5d s' "$1" "$2")
  echo "== stage $line"
  if [[ -n ${MAGCAL_STAGE_LOG:-} ]]; then echo "$line" >>"$MAGCAL_STAGE_LOG"; fi
}
