-- 0006 (PostgreSQL): the schema of the SQLite
-- migration 0007_products: installations and acceptance checks, append-only.
CREATE TABLE installations (
  seq bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id text NOT NULL UNIQUE,
  product_serial text COLLATE "C" NOT NULL,
  version bigint,
  status text NOT NULL CHECK (status IN ('accepted', 'rejected')),
  created_us bigint NOT NULL,
  sensor_serial text COLLATE "C" NOT NULL,
  factory_calibration_id text NOT NULL REFERENCES calibrations (id),
  factory_version bigint NOT NULL CHECK (factory_version > 0),
  station_id text NOT NULL,
  host text NOT NULL,
  unit text NOT NULL,
  effective text NOT NULL,
  parameter_digest text NOT NULL,
  document text NOT NULL,
  raw_content_type text NOT NULL,
  raw_content_encoding text NOT NULL,
  raw_codec text NOT NULL,
  raw_size_bytes bigint NOT NULL,
  raw_sha256 text NOT NULL,
  raw_data bytea NOT NULL,
  UNIQUE (product_serial, version),
  CHECK ((status = 'accepted') = (version IS NOT NULL))
);
CREATE INDEX installations_by_product ON installations (product_serial, seq);

CREATE TABLE acceptance_checks (
  seq bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id text NOT NULL UNIQUE,
  subject text NOT NULL CHECK (subject IN ('sensor', 'product')),
  serial text COLLATE "C" NOT NULL,
  set_version bigint NOT NULL CHECK (set_version > 0),
  passed boolean NOT NULL,
  created_us bigint NOT NULL,
  station_id text NOT NULL,
  document text NOT NULL,
  raw_content_type text NOT NULL,
  raw_content_encoding text NOT NULL,
  raw_codec text NOT NULL,
  raw_size_bytes bigint NOT NULL,
  raw_sha256 text NOT NULL,
  raw_data bytea NOT NULL
);
CREATE INDEX acceptance_checks_by_subject ON acceptance_checks (subject, serial, seq);

CREATE TRIGGER installations_are_immutable BEFORE UPDATE OR DELETE ON installations
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_change('installations');
CREATE TRIGGER installations_are_never_truncated BEFORE TRUNCATE ON installations
  FOR EACH STATEMENT EXECUTE FUNCTION magcal_refuse_change('installations');
CREATE TRIGGER acceptance_checks_are_immutable BEFORE UPDATE OR DELETE ON acceptance_checks
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_change('acceptance checks');
CREATE TRIGGER acceptance_checks_are_never_truncated BEFORE TRUNCATE ON acceptance_checks
  FOR EACH STATEMENT EXECUTE FUNCTION magcal_refuse_change('acceptance checks');
