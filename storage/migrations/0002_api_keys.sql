-- 0002: API keys, kept only as salted SHA-256 hashes of their secret part.
CREATE TABLE api_keys (
  id TEXT PRIMARY KEY NOT NULL,
  role TEXT NOT NULL CHECK (role IN ('station', 'reader', 'admin')),
  label TEXT NOT NULL,
  salt TEXT NOT NULL,
  secret_sha256 TEXT NOT NULL,
  created_us INTEGER NOT NULL,
  revoked_us INTEGER
) STRICT;
