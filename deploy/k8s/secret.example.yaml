# The API keys of magcal, as a Secret. NOT applied by kustomization.yaml: make the
# real one from your own keys, never commit it. One key per line, "ROLE TOKEN LABEL";
# make each token with
#   podman run --rm IMAGE keys generate      (or: magcal-server keys generate)
# then
#   kubectl create secret generic magcal-keys --from-file=keys.txt=./keys.txt
# The pod imports the file at every start (magcal-server keys import): adding a
# line and restarting the pod adds a key; to retire one, revoke it
# (DELETE /v1/keys/{id} or `keys revoke`) — removing its line alone does not.
apiVersion: v1
kind: Secret
metadata:
  name: magcal-keys
type: Opaque
stringData:
  keys.txt: |
    # role    token (from keys generate)                                                       label
    admin     0000000000000000.0000000000000000000000000000000000000000000000000000000000000000 ops on-call
    station   1111111111111111.1111111111111111111111111111111111111111111111111111111111111111 line 2 table 1
