# Debian's nginx in front of magcal (deploy/compose.yaml builds this image).
#   podman build --isolation=chroot --network=host --pull=never --format docker \
#     -f deploy/nginx/Dockerfile -t magcal-nginx:latest .
ARG DEBIAN_IMAGE=docker.io/library/debian:bookworm-slim
FROM ${DEBIAN_IMAGE}
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends nginx tini \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /etc/nginx/sites-enabled /etc/nginx/conf.d
COPY deploy/nginx/nginx.conf /etc/nginx/nginx.conf
COPY deploy/nginx/magcal-locations.inc /etc/nginx/magcal-locations.inc
COPY deploy/nginx/magcal.d/ /etc/nginx/magcal.d/
EXPOSE 8080 8443
HEALTHCHECK --interval=15s --timeout=5s --retries=3 CMD ["bash", "-c", \
  "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /nginx-health HTTP/1.0\\r\\n\\r\\n' >&3 && head -n1 <&3 | grep -q ' 200 '"]
STOPSIGNAL SIGQUIT
ENTRYPOINT ["/usr/bin/tini", "--", "nginx", "-e", "stderr", "-g", "daemon off;"]
