# magcal on Kubernetes: ONE replica with its own ReadWriteOnce volume.
#
# SQLite must never be shared between pods and never live on NFS (or any network
# filesystem): its locks are not reliable there, and two writers corrupt the
# database. So: replicas stays 1, the PVC is ReadWriteOnce on a local or block
# storage class, and OrderedReady makes the old pod stop before the new one starts.
# Scale by making magcal faster, not by adding replicas.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: magcal
  labels: {app.kubernetes.io/name: magcal}
spec:
  serviceName: magcal-headless
  replicas: 1   # never more: see above
  podManagementPolicy: OrderedReady
  updateStrategy: {type: RollingUpdate}
  selector:
    matchLabels: {app.kubernetes.io/name: magcal}
  template:
    metadata:
      labels: {app.kubernetes.io/name: magcal}
    spec:
      # The server drains in-flight requests on SIGTERM; a full-protocol fit is the longest.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001            # the PVC becomes writable by the magcal user
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: magcal
          image: magcal
          imagePullPolicy: IfNotPresent
          env:
            - {name: MAGCAL_LISTEN, value: "0.0.0.0:8080"}
            - {name: MAGCAL_DB, value: /var/lib/magcal/magcal.db}
            # After SIGTERM, keep answering (with /readyz at 503) while the endpoint
            # controller takes the pod out of the Service, then close the listener.
            - {name: MAGCAL_DRAIN_DELAY_MS, value: "5000"}
            # The keys come from the Secret magcal-keys (secret.example.yaml shows its
            # form): imported at every start, idempotently. With keys there, no
            # bootstrap key is ever written to the volume.
            - {name: MAGCAL_KEYS_FILE, value: /etc/magcal/keys/keys.txt}
            - {name: MAGCAL_BOOTSTRAP_KEY_FILE, value: ""}
          ports:
            - {name: http, containerPort: 8080}
          startupProbe:   # migrations of a large database may take a while on upgrade
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:  # 503 while draining or when the database is not ready
            httpGet: {path: /readyz, port: http}
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          livenessProbe:   # only "is the process serving HTTP": never restart for a busy database
            httpGet: {path: /livez, port: http}
            periodSeconds: 20
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 2Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            # A directory, never a single file: SQLite writes -wal and -shm beside the database.
            - {name: data, mountPath: /var/lib/magcal}
            - {name: tmp, mountPath: /tmp}
            - {name: keys, mountPath: /etc/magcal/keys, readOnly: true}
      volumes:
        - name: tmp
          emptyDir: {medium: Memory, sizeLimit: 64Mi}
        - name: keys
          secret:
            secretName: magcal-keys
            defaultMode: 0440   # group 10001 (fsGroup) reads it; nobody else
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: [ReadWriteOnce]   # never ReadWriteMany, never NFS
        # storageClassName: local-ssd  # a local or block-device class
        resources:
          requests: {storage: 10Gi}
