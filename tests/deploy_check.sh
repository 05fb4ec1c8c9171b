#!/usr/bin/env bash
# Checks of deploy/ that need no container engine (CTest DeployFilesHoldTheirPromises):
#  1. deploy/container/magcal-entrypoint with a stub in place of magcal-server: on a SQLite
#     file it insists on a writable volume directory and makes a bootstrap key on an empty
#     database; on a PostgreSQL MAGCAL_DB it needs no volume, refuses to start without
#     MAGCAL_KEYS_FILE, imports the keys and never writes a bootstrap key.
#  2. The scale-out manifests (deploy/compose.postgres.yaml, deploy/k8s-postgres) parse and say
#     what docs/operations.md promises: 3 replicas, a PodDisruptionBudget, probes on /readyz
#     and /livez, the database URL and password from Secrets, a read-only root filesystem.
#
#   tests/deploy_check.sh SOURCE_DIR
set -euo pipefail
src=${1:?usage: deploy_check.sh SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# ---- 1. the entrypoint ---------------------------------------------------------------------
sed "s|^server=/usr/local/bin/magcal-server|server=$work/stub|" \
  "$src/deploy/container/magcal-entrypoint" >"$work/entrypoint"
grep -q "^server=$work/stub" "$work/entrypoint" || { echo "FAIL: entrypoint has no server= line" >&2; exit 1; }
# The stub logs its arguments; `keys list` prints the active keys named in $STUB_ACTIVE.
cat >"$work/stub" <<'EOF'
#!/bin/sh
echo "$*" >>"$STUB_LOG"
if [ "$1 $2" = "keys list" ]; then
  i=0
  while [ "$i" -lt "${STUB_ACTIVE:-0}" ]; do
    printf 'k%s\tadmin\t2026-01-01\tactive\tl\n' "$i"
    i=$((i + 1))
  done
fi
if [ "$1 $2" = "keys create" ]; then echo "token-of-new-key"; fi
exit 0
EOF
chmod +x "$work/stub"
echo "admin t1 ops" >"$work/keys.txt"

# run_entrypoint NAME ENV...: runs it under `env -i` with the given variables; leaves
# $work/NAME.rc, $work/NAME.err and the stub's log $work/NAME.log.
run_entrypoint() {
  local name=$1
  shift
  set +e
  env -i PATH=/usr/bin:/bin STUB_LOG="$work/$name.log" "$@" sh "$work/entrypoint" --threads 4 \
    2>"$work/$name.err"
  echo $? >"$work/$name.rc"
  set -e
  touch "$work/$name.log"
}
expect_rc() { [[ $(cat "$work/$1.rc") == "$2" ]] || fail "$1: exit $(cat "$work/$1.rc"), want $2 ($(cat "$work/$1.err"))"; }
expect_err() { grep -q -- "$2" "$work/$1.err" || fail "$1: stderr lacks '$2': $(cat "$work/$1.err")"; }
expect_log() { grep -qx -- "$2" "$work/$1.log" || fail "$1: magcal-server was not run as '$2' ($(tr '\n' '|' <"$work/$1.log"))"; }
expect_no_log() { ! grep -q -- "$2" "$work/$1.log" || fail "$1: magcal-server was run with '$2'"; }

mkdir -p "$work/vol"
run_entrypoint sqlite-empty MAGCAL_DB="$work/vol/magcal.db"
expect_rc sqlite-empty 0
expect_log sqlite-empty "keys create --role admin --label bootstrap"
[[ -s $work/vol/bootstrap-admin.key ]] || fail "sqlite-empty: no bootstrap key file written"
expect_log sqlite-empty "--threads 4"

run_entrypoint sqlite-no-volume MAGCAL_DB="$work/missing/magcal.db"
expect_rc sqlite-no-volume 1
expect_err sqlite-no-volume "missing or not writable"

for db in "postgresql://magcal@db:5432/magcal" "host=db dbname=magcal user=magcal"; do
  run_entrypoint pg-no-keys MAGCAL_DB="$db"
  expect_rc pg-no-keys 1
  expect_err pg-no-keys "MAGCAL_KEYS_FILE"
  expect_no_log pg-no-keys "--threads"

  run_entrypoint pg MAGCAL_DB="$db" MAGCAL_KEYS_FILE="$work/keys.txt" \
    MAGCAL_BOOTSTRAP_KEY_FILE="$work/vol/pg-bootstrap.key"
  expect_rc pg 0
  expect_log pg "keys import $work/keys.txt"
  expect_no_log pg "keys create"
  expect_log pg "--threads 4"
  [[ ! -e $work/vol/pg-bootstrap.key ]] || fail "pg: a bootstrap key file was written"
done

# ---- 2. the scale-out manifests ------------------------------------------------------------
python3 - "$src" <<'EOF' || failures=$((failures + 1))
import sys, pathlib
try:
    import yaml
except ImportError:
    sys.exit("FAIL: python3-yaml is missing (deploy/install-deps.sh installs it)")
src = pathlib.Path(sys.argv[1])
problems = []
def check(cond, what):
    if not cond:
        problems.append(what)

compose = yaml.safe_load((src / "deploy/compose.postgres.yaml").read_text())
svc = compose["services"]
check(svc["magcal"]["deploy"]["replicas"] == 3, "compose: magcal replicas != 3")
check(svc["postgres"]["image"].startswith("docker.io/library/postgres:15"), "compose: not PostgreSQL 15")
env = svc["magcal"]["environment"]
check(str(env["MAGCAL_DB"]).startswith("postgresql://"), "compose: MAGCAL_DB is not a libpq URI")
check(":" not in str(env["MAGCAL_DB"]).split("@")[0].removeprefix("postgresql://"),
      "compose: a password in MAGCAL_DB")
check("MAGCAL_KEYS_FILE" in env, "compose: no MAGCAL_KEYS_FILE")
check(svc["magcal"].get("read_only") is True, "compose: magcal root filesystem writable")
check(svc["nginx"]["depends_on"]["magcal"]["condition"] == "service_healthy", "compose: nginx before magcal")

k8s = src / "deploy/k8s-postgres"
kust = yaml.safe_load((k8s / "kustomization.yaml").read_text())
docs = {}
for name in kust["resources"]:
    for d in yaml.safe_load_all((k8s / name).read_text()):
        docs[d["kind"]] = d
dep = docs["Deployment"]["spec"]
check(dep["replicas"] == 3, "k8s: replicas != 3")
check(docs["PodDisruptionBudget"]["spec"]["minAvailable"] == 2, "k8s: PDB minAvailable != 2")
c = dep["template"]["spec"]["containers"][0]
check(c["readinessProbe"]["httpGet"]["path"] == "/readyz", "k8s: readiness not /readyz")
check(c["livenessProbe"]["httpGet"]["path"] == "/livez", "k8s: liveness not /livez")
check(c["securityContext"]["readOnlyRootFilesystem"] is True, "k8s: root filesystem writable")
envs = {e["name"]: e for e in c["env"]}
for name in ("MAGCAL_DB", "PGPASSWORD"):
    check("secretKeyRef" in envs.get(name, {}).get("valueFrom", {}), f"k8s: {name} not from a Secret")
check(not any(v.get("persistentVolumeClaim") for v in dep["template"]["spec"]["volumes"]),
      "k8s: a replica mounts a volume claim")
check("volumeClaimTemplates" not in dep, "k8s: volume claim templates in a Deployment")
for p in problems:
    print("FAIL:", p, file=sys.stderr)
sys.exit(1 if problems else 0)
EOF

if ((failures > 0)); then
  echo "deploy_check: $failures failure(s)" >&2
  exit 1
fi
echo "deploy_check: entrypoint (SQLite and PostgreSQL modes) and scale-out manifests OK"
