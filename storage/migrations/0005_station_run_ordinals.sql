-- 0005: every quality-passed station run carries its place in its control series (docs/spec/
-- model.md §16.7), so that counting a series' runs since a time is two O(log N) lookups, not a
-- scan of the station's history: a check standard's series is its (station, serial), the
-- production series is the station's. A run whose quality failed is in no series (NULL). The
-- store writes the ordinal in the run's own transaction, under the write lock, as the newest
-- run's + 1 (created_us strictly increases in commit order, so the newest by time is the
-- highest). Rows written before this migration are numbered here in the same order; the
-- immutability trigger is lifted for that one statement only, inside this migration's
-- transaction.
ALTER TABLE station_runs ADD COLUMN series_ordinal INTEGER CHECK (series_ordinal > 0);

DROP TRIGGER station_runs_are_immutable;
UPDATE station_runs SET series_ordinal = o.n
FROM (SELECT calibration_seq,
             row_number() OVER (PARTITION BY station_id, kind,
                                CASE kind WHEN 'check_standard' THEN serial ELSE '' END
                                ORDER BY created_us, calibration_seq) AS n
      FROM station_runs WHERE quality_passed = 1) AS o
WHERE station_runs.calibration_seq = o.calibration_seq;
CREATE TRIGGER station_runs_are_immutable BEFORE UPDATE ON station_runs
BEGIN SELECT RAISE(ABORT, 'station runs are immutable'); END;

-- A check standard's series by time (station_runs_by_kind, from 0004, serves the production
-- series and the reads of every run of a kind).
CREATE INDEX station_runs_by_serial ON station_runs(station_id, kind, serial, quality_passed, created_us);
