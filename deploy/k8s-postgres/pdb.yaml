# A node drain or cluster upgrade never takes more than one replica at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: magcal
  labels: {app.kubernetes.io/name: magcal}
spec:
  minAvailable: 2
  selector:
    matchLabels: {app.kubernetes.io/name: magcal}
