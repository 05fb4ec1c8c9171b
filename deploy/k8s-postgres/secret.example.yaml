# The database Secret of deploy/k8s-postgres. NOT applied by kustomization.yaml: make the
# real one, never commit it:
#   kubectl create secret generic magcal-db \
#     --from-literal=url='postgresql://magcal@postgres.db.svc:5432/magcal?sslmode=verify-full&connect_timeout=5' \
#     --from-literal=password="$(cat pg-password)"
# The keys Secret magcal-keys is the same as for the single-node StatefulSet
# (deploy/k8s/secret.example.yaml).
apiVersion: v1
kind: Secret
metadata:
  name: magcal-db
type: Opaque
stringData:
  url: postgresql://magcal@postgres.db.svc:5432/magcal?sslmode=verify-full&connect_timeout=5
  password: change-me
