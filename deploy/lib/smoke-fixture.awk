# Writes a small calibration request (docs/spec/api.md) for deploy/container-smoke.sh:
# the static attitudes of protocol steps 3 and 4 (docs/spec/model.md section 10, every
# 10 degrees instead of 5, 144 attitudes), taken twice: once to fit, once to validate. The
# sensor is the truth of docs/spec/model.md section 11 (V = M * C(beta,alpha,gamma) * b + c,
# M in V/gauss), the field the measured one below with the yaw zero on magnetic
# north (so b = (H, -Z, 0) in NSE), plus 1 mV of deterministic noise.
#   awk -f smoke-fixture.awk > body.json
function rad(d) { return d * 3.14159265358979323846 / 180 }
# Deterministic uniform noise in [-sqrt(3), sqrt(3)] mV (rms 1 mV): the Park-Miller
# generator, whose products stay below 2^53 and so are exact in awk's doubles.
function noise() {
  seed = (seed * 16807) % 2147483647
  return (seed / 2147483647 * 2 - 1) * sqrt(3) * 1e-3
}
function emit(segment, b, a, g,    cb, sb, ca, sa, cg, sg, C, Bb, i, j, v) {
  cb = cos(rad(b)); sb = sin(rad(b)); ca = cos(rad(a)); sa = sin(rad(a))
  cg = cos(rad(g)); sg = sin(rad(g))
  # C(beta, alpha, gamma), docs/spec/model.md section 2.1 (nav NSE -> body).
  C[1,1] = ca*cb;            C[1,2] = sa;     C[1,3] = -ca*sb
  C[2,1] = sg*sb - cg*sa*cb; C[2,2] = cg*ca;  C[2,3] = cg*sa*sb + sg*cb
  C[3,1] = cg*sb + sg*sa*cb; C[3,2] = -sg*ca; C[3,3] = cg*cb - sg*sa*sb
  for (i = 1; i <= 3; i++) Bb[i] = C[i,1]*bn[1] + C[i,2]*bn[2] + C[i,3]*bn[3]
  row = sprintf("[%d, %.1f, %.1f, %.1f", segment, b, a, g)
  for (i = 1; i <= 3; i++) {
    v = c[i] + noise()
    for (j = 1; j <= 3; j++) v += M[i,j] * 1e-5 * Bb[j]
    row = row sprintf(", %.6f", v)
  }
  rows = rows (nrows++ ? ",\n" : "\n") row "]"
}
BEGIN {
  seed = 20261213
  F = 50944.5; I = 48.135
  bn[1] = F * cos(rad(I)); bn[2] = -F * sin(rad(I)); bn[3] = 0
  M[1,1] = 4.07525;  M[1,2] = 0.22784; M[1,3] = 0.08637
  M[2,1] = 0.04640;  M[2,2] = 3.68338; M[2,3] = 0.15155
  M[3,1] = -0.15126; M[3,2] = 0.16674; M[3,3] = 4.24283
  c[1] = 2.51178; c[2] = 2.46080; c[3] = 2.53820
  for (segment = 0; segment <= 1; segment++) {
    for (g = 0; g < 360; g += 10) { emit(segment, 45, 30, g); emit(segment, -45, 30, g) }
    for (b = 0; b < 360; b += 10) { emit(segment, b, 20, 0); emit(segment, b, 30, 130) }
  }
  printf "{\"station_id\": \"container-smoke\",\n"
  printf " \"site\": {\"latitude_deg\": 30.67, \"longitude_deg\": 104.06, \"altitude_m\": 500, \"date\": \"2020-01-01\"},\n"
  printf " \"reference\": {\"total_nT\": %.1f, \"inclination_deg\": %.3f, \"declination_deg\": -2.276},\n", F, I
  printf " \"turntable\": {\"yaw_zero\": \"magnetic_north\"},\n"
  printf " \"method\": \"auto\", \"output_unit\": \"V\",\n"
  printf " \"segments\": [{\"id\": 0, \"kind\": \"static\", \"role\": \"fit\"}, {\"id\": 1, \"kind\": \"static\", \"role\": \"validate\"}],\n"
  printf " \"samples\": {\"columns\": [\"segment\", \"yaw_deg\", \"pitch_deg\", \"roll_deg\", \"vx\", \"vy\", \"vz\"],\n"
  printf "  \"rows\": [%s]}}\n", rows
}
