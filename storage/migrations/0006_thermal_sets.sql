-- 0006: thermal parameter sets (docs/spec/api.md §10, model.md §18). A thermal set is the
-- thermal model fitted across accepted plateau calibrations of one sensor; it takes the next
-- version of the sensor's ONE version sequence (the one accepted calibrations take theirs
-- from) and becomes its current parameter set: sensors.current_version is then its version
-- (sensors.current_seq keeps naming the latest accepted calibration). M and c are the
-- model's value at T₀; `temperature` is the parameter set's temperature block as the API
-- rendered it (its digest covers it). Only a model whose verdict passed is stored.
CREATE TABLE thermal_sets (
  seq INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  serial TEXT NOT NULL REFERENCES sensors(serial),
  version INTEGER NOT NULL CHECK (version >= 1),
  created_us INTEGER NOT NULL,
  unit TEXT NOT NULL,
  m11 REAL NOT NULL, m12 REAL NOT NULL, m13 REAL NOT NULL,
  m21 REAL NOT NULL, m22 REAL NOT NULL, m23 REAL NOT NULL,
  m31 REAL NOT NULL, m32 REAL NOT NULL, m33 REAL NOT NULL,
  c1 REAL NOT NULL, c2 REAL NOT NULL, c3 REAL NOT NULL,
  parameter_digest TEXT NOT NULL,
  temperature TEXT NOT NULL,
  document TEXT NOT NULL,
  request TEXT NOT NULL,
  UNIQUE (serial, version)
) STRICT;

-- The plateau calibrations a thermal set was fitted on, in the order the request named them.
CREATE TABLE thermal_set_plateaus (
  thermal_seq INTEGER NOT NULL REFERENCES thermal_sets(seq),
  position INTEGER NOT NULL CHECK (position >= 0),
  calibration_seq INTEGER NOT NULL REFERENCES calibrations(seq),
  PRIMARY KEY (thermal_seq, position)
) STRICT, WITHOUT ROWID;

-- One version sequence per sensor across both tables.
CREATE TRIGGER thermal_sets_share_the_version_sequence BEFORE INSERT ON thermal_sets
WHEN EXISTS (SELECT 1 FROM calibrations WHERE serial = NEW.serial AND version = NEW.version)
BEGIN SELECT RAISE(ABORT, 'a calibration of this serial holds this version'); END;
CREATE TRIGGER calibrations_share_the_version_sequence BEFORE INSERT ON calibrations
WHEN NEW.version IS NOT NULL AND
     EXISTS (SELECT 1 FROM thermal_sets WHERE serial = NEW.serial AND version = NEW.version)
BEGIN SELECT RAISE(ABORT, 'a thermal set of this serial holds this version'); END;

CREATE TRIGGER thermal_sets_are_immutable BEFORE UPDATE ON thermal_sets
BEGIN SELECT RAISE(ABORT, 'thermal sets are immutable'); END;
CREATE TRIGGER thermal_sets_are_never_deleted BEFORE DELETE ON thermal_sets
BEGIN SELECT RAISE(ABORT, 'thermal sets are never deleted'); END;
CREATE TRIGGER thermal_set_plateaus_are_immutable BEFORE UPDATE ON thermal_set_plateaus
BEGIN SELECT RAISE(ABORT, 'thermal set plateaus are immutable'); END;
CREATE TRIGGER thermal_set_plateaus_are_never_deleted BEFORE DELETE ON thermal_set_plateaus
BEGIN SELECT RAISE(ABORT, 'thermal set plateaus are never deleted'); END;
