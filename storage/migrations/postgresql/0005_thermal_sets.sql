-- 0005 (PostgreSQL): the schema of the SQLite migration 0006: thermal parameter sets
-- (docs/spec/api.md §10, model.md §18) in the sensor's one version sequence, append-only
-- like the calibrations.
CREATE TABLE thermal_sets (
  seq bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id text NOT NULL UNIQUE,
  serial text COLLATE "C" NOT NULL REFERENCES sensors (serial),
  version bigint NOT NULL CHECK (version >= 1),
  created_us bigint NOT NULL,
  unit text NOT NULL,
  m11 double precision NOT NULL, m12 double precision NOT NULL, m13 double precision NOT NULL,
  m21 double precision NOT NULL, m22 double precision NOT NULL, m23 double precision NOT NULL,
  m31 double precision NOT NULL, m32 double precision NOT NULL, m33 double precision NOT NULL,
  c1 double precision NOT NULL, c2 double precision NOT NULL, c3 double precision NOT NULL,
  parameter_digest text NOT NULL,
  temperature text NOT NULL,
  document text NOT NULL,
  request text NOT NULL,
  UNIQUE (serial, version)
);

CREATE TABLE thermal_set_plateaus (
  thermal_seq bigint NOT NULL REFERENCES thermal_sets (seq),
  position integer NOT NULL CHECK (position >= 0),
  calibration_seq bigint NOT NULL REFERENCES calibrations (seq),
  PRIMARY KEY (thermal_seq, position)
);

-- One version sequence per sensor across both tables (writes hold the store's write lock;
-- this refuses what a writer that did not would do).
CREATE FUNCTION magcal_refuse_shared_version() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF NEW.version IS NOT NULL AND EXISTS (
       SELECT 1 FROM calibrations WHERE serial = NEW.serial AND version = NEW.version
       UNION ALL
       SELECT 1 FROM thermal_sets WHERE serial = NEW.serial AND version = NEW.version) THEN
    RAISE EXCEPTION 'version % of % is taken', NEW.version, NEW.serial
      USING ERRCODE = 'unique_violation';
  END IF;
  RETURN NEW;
END;
$$;
CREATE TRIGGER thermal_sets_share_the_version_sequence BEFORE INSERT ON thermal_sets
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_shared_version();
CREATE TRIGGER calibrations_share_the_version_sequence BEFORE INSERT ON calibrations
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_shared_version();

CREATE TRIGGER thermal_sets_are_immutable BEFORE UPDATE OR DELETE ON thermal_sets
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_change('thermal sets');
CREATE TRIGGER thermal_sets_are_never_truncated BEFORE TRUNCATE ON thermal_sets
  FOR EACH STATEMENT EXECUTE FUNCTION magcal_refuse_change('thermal sets');
CREATE TRIGGER thermal_set_plateaus_are_immutable BEFORE UPDATE OR DELETE ON thermal_set_plateaus
  FOR EACH ROW EXECUTE FUNCTION magcal_refuse_change('thermal set plateaus');
CREATE TRIGGER thermal_set_plateaus_are_never_truncated BEFORE TRUNCATE ON thermal_set_plateaus
  FOR EACH STATEMENT EXECUTE FUNCTION magcal_refuse_change('thermal set plateaus');
