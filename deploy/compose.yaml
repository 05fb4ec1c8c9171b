# magcal behind Debian's nginx, with the database on a named volume.
#
#   docker compose -f deploy/compose.yaml up -d --build        (or: podman-compose ...)
#   docker compose -f deploy/compose.yaml -f deploy/compose.tls.yaml up -d   (TLS on 8443)
#
# First start on an empty volume: the entrypoint creates the first admin key and
# writes it to /var/lib/magcal/bootstrap-admin.key (mode 0600). Read it once, keep it
# in your secret store, delete the file (docs/operations.md, "First start"):
#   docker compose -f deploy/compose.yaml exec magcal cat /var/lib/magcal/bootstrap-admin.key
#   docker compose -f deploy/compose.yaml exec magcal rm /var/lib/magcal/bootstrap-admin.key
# Station and reader keys:
#   docker compose -f deploy/compose.yaml exec magcal magcal-server keys create --role station --label line2-table1
name: magcal

services:
  magcal:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: magcal:latest
    restart: unless-stopped
    environment:
      MAGCAL_LISTEN: 0.0.0.0:8080
      MAGCAL_DB: /var/lib/magcal/magcal.db
    volumes:
      # A directory, never a single file: SQLite writes magcal.db-wal and -shm beside it.
      - magcal-data:/var/lib/magcal
    read_only: true
    tmpfs:
      - /tmp:size=64m,mode=1777
    user: "10001:10001"
    cap_drop: [ALL]
    security_opt: [no-new-privileges:true]
    # Not published: only nginx (and a Prometheus on this network) reach it.
    expose: ["8080"]
    healthcheck:
      test: ["CMD", "/usr/local/bin/magcal-server", "healthcheck"]
      interval: 15s
      timeout: 5s
      start_period: 20s
      retries: 3
    # SIGTERM, then this long to drain in-flight requests before SIGKILL.
    stop_grace_period: 30s

  nginx:
    build:
      context: ..
      dockerfile: deploy/nginx/Dockerfile
    image: magcal-nginx:latest
    restart: unless-stopped
    depends_on:
      magcal:
        condition: service_healthy
    ports:
      - "8080:8080"
    read_only: true
    tmpfs:
      - /tmp:size=512m,mode=1777   # request bodies are buffered here before they reach magcal
    cap_drop: [ALL]
    cap_add: [CHOWN, SETUID, SETGID]   # the master drops to www-data (nginx.conf)
    security_opt: [no-new-privileges:true]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /nginx-health HTTP/1.0\\r\\n\\r\\n' >&3 && head -n1 <&3 | grep -q ' 200 '"]
      interval: 15s
      timeout: 5s
      retries: 3

volumes:
  magcal-data:
