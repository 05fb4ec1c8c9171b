-- 0004: every quality-passed station run carries its place in its control series, as SQLite's
-- 0005_station_run_ordinals.sql says (docs/spec/model.md §16.7): a check standard's series is
-- its (station, serial), the production series is the station's; a failed run is in none
-- (NULL). Rows written before this migration are numbered here; the immutability trigger is
-- disabled for that one statement only, inside this migration's transaction.
ALTER TABLE station_runs ADD COLUMN series_ordinal bigint CHECK (series_ordinal > 0);

ALTER TABLE station_runs DISABLE TRIGGER station_runs_are_immutable;
UPDATE station_runs AS r SET series_ordinal = o.n
FROM (SELECT calibration_seq,
             row_number() OVER (PARTITION BY station_id, kind,
                                CASE kind WHEN 'check_standard' THEN serial ELSE '' END
                                ORDER BY created_us, calibration_seq) AS n
      FROM station_runs WHERE quality_passed) AS o
WHERE r.calibration_seq = o.calibration_seq;
ALTER TABLE station_runs ENABLE TRIGGER station_runs_are_immutable;

CREATE INDEX station_runs_by_serial ON station_runs (station_id, kind, serial, quality_passed, created_us);
