-- 0007: products (docs/spec/api.md §11,
-- docs/spec/model.md §17). An installation is the host's soft and hard iron fitted on top of
-- one factory calibration of the sensor; accepted ones are versioned per product serial
-- (1, 2, 3…), rejected ones are kept without a version. An acceptance check ("as found") is
-- kept per sensor or product serial with the set version it used. Each row carries its raw
-- body as raw_samples does (codec, size, SHA-256), and nothing is updated or deleted.
CREATE TABLE installations (
  seq INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  product_serial TEXT NOT NULL,
  version INTEGER,
  status TEXT NOT NULL CHECK (status IN ('accepted', 'rejected')),
  created_us INTEGER NOT NULL,
  sensor_serial TEXT NOT NULL,
  factory_calibration_id TEXT NOT NULL REFERENCES calibrations(id),
  factory_version INTEGER NOT NULL CHECK (factory_version > 0),
  station_id TEXT NOT NULL,
  -- S row by row then h (nT), and M row by row then c: 12 numbers as %.17g, space-separated.
  host TEXT NOT NULL,
  unit TEXT NOT NULL,
  effective TEXT NOT NULL,
  parameter_digest TEXT NOT NULL,
  document TEXT NOT NULL,
  raw_content_type TEXT NOT NULL,
  raw_content_encoding TEXT NOT NULL,
  raw_codec TEXT NOT NULL,
  raw_size_bytes INTEGER NOT NULL,
  raw_sha256 TEXT NOT NULL,
  raw_data BLOB NOT NULL,
  UNIQUE (product_serial, version),
  CHECK ((status = 'accepted') = (version IS NOT NULL))
) STRICT;
CREATE INDEX installations_by_product ON installations(product_serial, seq);

CREATE TABLE acceptance_checks (
  seq INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  subject TEXT NOT NULL CHECK (subject IN ('sensor', 'product')),
  serial TEXT NOT NULL,
  set_version INTEGER NOT NULL CHECK (set_version > 0),
  passed INTEGER NOT NULL CHECK (passed IN (0, 1)),
  created_us INTEGER NOT NULL,
  station_id TEXT NOT NULL,
  document TEXT NOT NULL,
  raw_content_type TEXT NOT NULL,
  raw_content_encoding TEXT NOT NULL,
  raw_codec TEXT NOT NULL,
  raw_size_bytes INTEGER NOT NULL,
  raw_sha256 TEXT NOT NULL,
  raw_data BLOB NOT NULL
) STRICT;
CREATE INDEX acceptance_checks_by_subject ON acceptance_checks(subject, serial, seq);

CREATE TRIGGER installations_are_immutable BEFORE UPDATE ON installations
BEGIN SELECT RAISE(ABORT, 'installations are immutable'); END;
CREATE TRIGGER installations_are_never_deleted BEFORE DELETE ON installations
BEGIN SELECT RAISE(ABORT, 'installations are never deleted'); END;
CREATE TRIGGER acceptance_checks_are_immutable BEFORE UPDATE ON acceptance_checks
BEGIN SELECT RAISE(ABORT, 'acceptance checks are immutable'); END;
CREATE TRIGGER acceptance_checks_are_never_deleted BEFORE DELETE ON acceptance_checks
BEGIN SELECT RAISE(ABORT, 'acceptance checks are never deleted'); END;
