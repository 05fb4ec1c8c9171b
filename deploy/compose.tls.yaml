# TLS termination at nginx, on top of deploy/compose.yaml:
#   docker compose -f deploy/compose.yaml -f deploy/compose.tls.yaml up -d
# Put the certificate chain and its key in deploy/tls/tls.crt and deploy/tls/tls.key
# (readable by uid 33, www-data, inside the container), or change the paths below.
services:
  nginx:
    ports:
      - "8443:8443"
    volumes:
      - ./nginx/tls.conf:/etc/nginx/magcal.d/tls.conf:ro
      - ./tls:/etc/nginx/tls:ro
