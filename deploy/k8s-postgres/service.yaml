# What an ingress (or nginx) and the stations use; any ready replica answers.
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
