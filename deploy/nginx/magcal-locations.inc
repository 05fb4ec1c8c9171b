# The locations of the magcal site, shared by the plain and the TLS server block.

limit_conn magcal_conn 20;
limit_req zone=magcal_read burst=40 nodelay;

proxy_http_version 1.1;
proxy_set_header Connection "";
proxy_set_header Host $host;
proxy_set_header X-Request-Id $magcal_request_id;
proxy_set_header X-Forwarded-For $proxy_add_x_forwarded_for;
proxy_set_header X-Forwarded-Proto $scheme;
# magcal ignores Range; do not even pass it (nor its If-Range).
proxy_set_header Range "";
proxy_set_header If-Range "";
proxy_connect_timeout 5s;
proxy_send_timeout 30s;
proxy_read_timeout 30s;
# A problem+json answer from magcal passes through unchanged; nginx's own
# errors (413, 429, 502, 504) are plain, with the status that says what happened.
proxy_intercept_errors off;

# Calibration upload: the big bodies, the slow answers (a robust fit of a full
# protocol), and the stricter upload rate.
location ~ "^/v1/sensors/[A-Za-z0-9._-]{1,64}/calibrations$" {
  client_max_body_size 64m;
  # limit_req is inherited only when a level has none of its own: state both.
  limit_req zone=magcal_read burst=40 nodelay;
  limit_req zone=magcal_upload burst=10 nodelay;
  proxy_read_timeout 120s;
  proxy_pass http://magcal;
}

# Operations endpoints for Prometheus stay inside the compose network.
location = /metrics {
  return 404;
}

location = /nginx-health {
  access_log off;
  default_type text/plain;
  return 200 "ok\n";
}

location / {
  proxy_pass http://magcal;
}
