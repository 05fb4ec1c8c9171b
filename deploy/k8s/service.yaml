# The headless Service gives the StatefulSet's pod its stable name (magcal-0.magcal-headless);
# the ClusterIP Service is what an ingress or the stations use.
apiVersion: v1
kind: Service
metadata:
  name: magcal-headless
  labels: {app.kubernetes.io/name: magcal}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: magcal}
  ports:
    - {name: http, port: 8080, targetPort: http}
---
apiVersion: v1
kind: Service
metadata:
  name: magcal
  labels: {app.kubernetes.io/name: magcal}
  annotations:
    prometheus.io/scrape: "true"
    prometheus.io/port: "8080"
    prometheus.io/path: /metrics
spec:
  type: ClusterIP
  selector: {app.kubernetes.io/name: magcal}
  ports:
    - {name: http, port: 8080, targetPort: http}
