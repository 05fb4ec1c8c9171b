# magcal scaled out: nginx -> 3 stateless magcal replicas -> one PostgreSQL 15.
# The single-node default (deploy/compose.yaml, SQLite on a volume) stays as it is;
# this file stands alone.
#
#   printf '%s\n' "$(openssl rand -hex 24)" > deploy/secrets/pg-password   # once, mode 0600
#   magcal-server keys generate ...  > deploy/secrets/keys.txt              # "ROLE TOKEN LABEL" lines
#   docker compose -f deploy/compose.postgres.yaml up -d --build
#
# No replica keeps state: the calibrations, raw samples, parameter sets, idempotency
# records and API keys all live in PostgreSQL, so any replica answers any request and a
# retried POST with the same Idempotency-Key gets the first answer from whichever replica
# it reaches. Schema migrations are applied once, by the first replica to start (under a
# PostgreSQL advisory lock); the others wait for it. See docs/operations.md,
# "PostgreSQL and several replicas", for the runbook (outages, migrate-store, backup).
name: magcal-pg

services:
  postgres:
    # Debian-based official image of PostgreSQL 15.
    image: docker.io/library/postgres:15-bookworm
    restart: unless-stopped
    environment:
      POSTGRES_USER: magcal
      POSTGRES_DB: magcal
      POSTGRES_PASSWORD_FILE: /run/secrets/pg-password
    secrets: [pg-password]
    volumes:
      - pg-data:/var/lib/postgresql/data
    expose: ["5432"]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "magcal", "-d", "magcal"]
      interval: 5s
      timeout: 3s
      retries: 12
    stop_grace_period: 60s

  magcal:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: magcal:latest
    restart: unless-stopped
    deploy:
      replicas: 3
    depends_on:
      postgres:
        condition: service_healthy
    environment:
      MAGCAL_LISTEN: 0.0.0.0:8080
      # libpq URI; the password comes from PGPASSFILE, never from the URI or a log line.
      MAGCAL_DB: postgresql://magcal@postgres:5432/magcal?connect_timeout=5
      PGPASSFILE: /run/secrets/pgpass
      # Keys are imported at every start (idempotent); no bootstrap key is written.
      MAGCAL_KEYS_FILE: /run/secrets/keys.txt
      MAGCAL_BOOTSTRAP_KEY_FILE: ""
      MAGCAL_DRAIN_DELAY_MS: "2000"
    secrets:
      - source: pgpass
        mode: 0400
        uid: "10001"
      - source: keys
        target: keys.txt
        mode: 0400
        uid: "10001"
    read_only: true
    tmpfs:
      - /tmp:size=64m,mode=1777
    user: "10001:10001"
    cap_drop: [ALL]
    security_opt: [no-new-privileges:true]
    expose: ["8080"]
    healthcheck:
      test: ["CMD", "/usr/local/bin/magcal-server", "healthcheck"]
      interval: 15s
      timeout: 5s
      start_period: 20s
      retries: 3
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
      - /tmp:size=512m,mode=1777
    cap_drop: [ALL]
    cap_add: [CHOWN, SETUID, SETGID]
    security_opt: [no-new-privileges:true]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /nginx-health HTTP/1.0\\r\\n\\r\\n' >&3 && head -n1 <&3 | grep -q ' 200 '"]
      interval: 15s
      timeout: 5s
      retries: 3

secrets:
  pg-password:
    file: ./secrets/pg-password
  # One line "postgres:5432:magcal:magcal:PASSWORD" (libpq's password file format).
  pgpass:
    file: ./secrets/pgpass
  keys:
    file: ./secrets/keys.txt

volumes:
  pg-data:
