# magcal on Kubernetes with PostgreSQL: a stateless Deployment of 3 replicas. Nothing is
# kept in the pod (the root filesystem is read-only, /tmp is a small memory volume): every
# calibration, raw sample set, parameter set, idempotency record and key lives in
# PostgreSQL, so pods may be rescheduled, scaled and rolled freely. Schema migrations are
# applied by the first pod to start, under a PostgreSQL advisory lock.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: magcal
  labels: {app.kubernetes.io/name: magcal}
spec:
  replicas: 3
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  selector:
    matchLabels: {app.kubernetes.io/name: magcal}
  template:
    metadata:
      labels: {app.kubernetes.io/name: magcal}
    spec:
      # The server drains in-flight requests on SIGTERM; a full-protocol fit is the longest.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      # One replica per node where the cluster has enough nodes.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: {app.kubernetes.io/name: magcal}
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001   # the Secret files become readable by the magcal group
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: magcal
          image: magcal
          imagePullPolicy: IfNotPresent
          env:
            - {name: MAGCAL_LISTEN, value: "0.0.0.0:8080"}
            # libpq URI without a password, from the Secret magcal-db (key "url"), e.g.
            # postgresql://magcal@postgres.db.svc:5432/magcal?sslmode=verify-full&connect_timeout=5
            - name: MAGCAL_DB
              valueFrom: {secretKeyRef: {name: magcal-db, key: url}}
            # The password: libpq reads PGPASSWORD itself; the server never logs it.
            - name: PGPASSWORD
              valueFrom: {secretKeyRef: {name: magcal-db, key: password}}
            - {name: MAGCAL_DRAIN_DELAY_MS, value: "5000"}
            # The keys come from the Secret magcal-keys (deploy/k8s/secret.example.yaml
            # shows its form), imported at every start, idempotently; no bootstrap key.
            - {name: MAGCAL_KEYS_FILE, value: /etc/magcal/keys/keys.txt}
            - {name: MAGCAL_BOOTSTRAP_KEY_FILE, value: ""}
          ports:
            - {name: http, containerPort: 8080}
          startupProbe:   # the first pod applies the migrations; the others wait on its lock
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:  # 503 while draining or while PostgreSQL is unreachable
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:   # only "is the process serving HTTP": never restart for a database outage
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
            - {name: tmp, mountPath: /tmp}
            - {name: keys, mountPath: /etc/magcal/keys, readOnly: true}
      volumes:
        - name: tmp
          emptyDir: {medium: Memory, sizeLimit: 64Mi}
        - name: keys
          secret:
            secretName: magcal-keys
            defaultMode: 0440
