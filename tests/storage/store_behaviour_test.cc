// The store's behavioural suite: every operation of magcal::store::Store, with the same
// assertions on every backend (store_backend.h; instantiated in sqlite_store_test.cc for
// SQLite in memory and on a file, and in postgres_store_test.cc for PostgreSQL).

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "magcal/storage/sqlite_store.h"
#include "store_backend.h"
#include "store_test_util.h"

namespace magcal::storage::testing {
namespace {

using store::CalibrationStatus;

TEST_P(StoreTest, AcceptedCalibrationsGetConsecutiveVersionsPerSerial) {
  EXPECT_EQ(Add("A", true, 1).calibration.version, 1);
  EXPECT_EQ(Add("A", true, 2).calibration.version, 2);
  EXPECT_EQ(Add("B", true, 3).calibration.version, 1);
  EXPECT_EQ(Add("A", false, 4).calibration.version, std::nullopt);
  EXPECT_EQ(Add("A", true, 5).calibration.version, 3);
  EXPECT_EQ(Add("B", true, 6).calibration.version, 2);
}

TEST_P(StoreTest, CurrentParametersAreTheLatestAcceptedCalibration) {
  Add("A", true, 1);
  const auto second = Add("A", true, 2).calibration;
  Add("A", false, 3);  // rejected after it: must not become current
  const auto current = store_->FindCurrentParameters("A");
  ASSERT_TRUE(current);
  EXPECT_EQ(current->version, 2);
  EXPECT_EQ(current->calibration_id, second.id);
  EXPECT_EQ(current->created_at, second.created_at);
  EXPECT_EQ(current->digest, second.parameter_digest);
  EXPECT_EQ(current->parameters.unit, "V");
  const auto expected = MakeCalibration("A", true, 2).parameters.model;
  EXPECT_EQ(current->parameters.model.matrix, expected.matrix);
  EXPECT_EQ(current->parameters.model.offset, expected.offset);
}

TEST_P(StoreTest, PinnedVersionsStayReadableAfterNewerOnes) {
  const auto first = Add("A", true, 1).calibration;
  Add("A", true, 2);
  const auto pinned = store_->FindParameters("A", 1);
  ASSERT_TRUE(pinned);
  EXPECT_EQ(pinned->calibration_id, first.id);
  EXPECT_EQ(pinned->parameters.model.matrix, MakeCalibration("A", true, 1).parameters.model.matrix);
  EXPECT_FALSE(store_->FindParameters("A", 3));
  EXPECT_FALSE(store_->FindParameters("B", 1));
}

TEST_P(StoreTest, RejectedCalibrationIsStoredButNeverCurrent) {
  const auto r = Add("R", false, 7).calibration;
  EXPECT_FALSE(store_->FindCurrentParameters("R"));
  const auto sensor = store_->FindSensor("R");
  ASSERT_TRUE(sensor);
  EXPECT_EQ(sensor->calibration_count, 1);
  EXPECT_EQ(sensor->current_version, std::nullopt);
  EXPECT_EQ(sensor->first_seen, r.created_at);
  const auto found = store_->FindCalibration(r.id);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->status, CalibrationStatus::kRejected);
  EXPECT_EQ(found->parameter_digest, "");
}

TEST_P(StoreTest, FindCalibrationReturnsEverythingThatWasWritten) {
  const store::NewCalibration in = MakeCalibration("S-1.x_y", true, 42);
  const auto added = store_->AddCalibration(in, Render, std::nullopt).calibration;
  EXPECT_EQ(added.id.size(), 32u);
  const auto got = store_->FindCalibration(added.id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->id, added.id);
  EXPECT_EQ(got->serial, in.serial);
  EXPECT_EQ(got->status, CalibrationStatus::kAccepted);
  EXPECT_EQ(got->version, 1);
  EXPECT_EQ(got->created_at, added.created_at);
  EXPECT_EQ(got->station_id, in.station_id);
  EXPECT_EQ(got->method, in.method);
  EXPECT_EQ(got->site.latitude_deg, in.site.latitude_deg);
  EXPECT_EQ(got->site.longitude_deg, in.site.longitude_deg);
  EXPECT_EQ(got->site.altitude_m, in.site.altitude_m);
  EXPECT_EQ(got->site.date, in.site.date);
  EXPECT_EQ(got->reference.source, in.reference.source);
  EXPECT_EQ(got->reference.north_nT, in.reference.north_nT);
  EXPECT_EQ(got->reference.east_nT, in.reference.east_nT);
  EXPECT_EQ(got->reference.down_nT, in.reference.down_nT);
  EXPECT_EQ(got->reference.total_nT, in.reference.total_nT);
  EXPECT_EQ(got->reference.inclination_deg, in.reference.inclination_deg);
  EXPECT_EQ(got->reference.declination_deg, in.reference.declination_deg);
  EXPECT_EQ(got->parameters.unit, in.parameters.unit);
  EXPECT_EQ(got->parameters.model.matrix, in.parameters.model.matrix);
  EXPECT_EQ(got->parameters.model.offset, in.parameters.model.offset);
  EXPECT_TRUE(got->quality_passed);
  EXPECT_EQ(got->parameter_digest, added.parameter_digest);
  EXPECT_EQ(got->document, added.document);
  EXPECT_NE(got->document.find(added.id), std::string::npos);
  EXPECT_FALSE(store_->FindCalibration("0123456789abcdef0123456789abcdef"));
}

TEST_P(StoreTest, CreatedTimesStrictlyIncreaseInCommitOrder) {
  store::Timestamp last{};
  for (int i = 0; i < 20; ++i) {
    const auto c = Add("T", i % 2 == 0, i).calibration;
    EXPECT_GT(c.created_at, last);
    last = c.created_at;
  }
}

TEST_P(StoreTest, RawSamplesReadBackByteIdentical) {
  // A compressible CSV (deflated inside), incompressible bytes sent as gzip (kept as is),
  // every byte value including NUL, and an empty body.
  std::string binary;
  for (unsigned i = 0; i < 70000; ++i) binary.push_back(static_cast<char>((i * 2654435761u) >> 24));
  for (int i = 0; i < 256; ++i) binary.push_back(static_cast<char>(i));
  const std::vector<store::RawSamples> bodies = {
      {"text/csv", "", testing::SampleCsv(3, 5000)},
      {"application/json", "gzip", binary},
      {"text/csv", "identity", ""},
  };
  for (const auto& body : bodies) {
    auto c = MakeCalibration("RAW", true, 1);
    c.samples = body;
    const auto id = store_->AddCalibration(c, Render, std::nullopt).calibration.id;
    const auto back = store_->FindRawSamples(id);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->content_type, body.content_type);
    EXPECT_EQ(back->content_encoding, body.content_encoding);
    EXPECT_EQ(back->bytes.size(), body.bytes.size());
    EXPECT_TRUE(back->bytes == body.bytes);
  }
  EXPECT_FALSE(store_->FindRawSamples("nope"));
}

TEST_P(StoreTest, ListsCalibrationsNewestFirstAcrossPages) {
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(Add("L", i != 3, i).calibration.id);
  Add("OTHER", true, 99);
  std::vector<std::string> listed;
  store::PageRequest page{"", 3};
  std::vector<std::size_t> sizes;
  do {
    const auto p = store_->ListCalibrations("L", page);
    sizes.push_back(p.items.size());
    for (const auto& c : p.items) listed.push_back(c.id);
    page.page_token = p.next_page_token;
  } while (!page.page_token.empty());
  EXPECT_EQ(sizes, (std::vector<std::size_t>{3, 3, 1}));
  EXPECT_EQ(listed, std::vector<std::string>(ids.rbegin(), ids.rend()));
  EXPECT_TRUE(store_->ListCalibrations("NONE", {"", 10}).items.empty());
  // A page exactly as long as what remains has no next token.
  EXPECT_TRUE(store_->ListCalibrations("L", {"", 7}).next_page_token.empty());
}

TEST_P(StoreTest, RejectsBadPageTokensAndSizesWithAClearError) {
  for (const char* token : {"x", "c", "c12a", "p12", "c-1"}) {
    try {
      store_->ListCalibrations("L", {token, 10});
      ADD_FAILURE() << "token " << token << " was accepted";
    } catch (const magcal::Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("page_token"), std::string::npos);
    }
  }
  EXPECT_THROW(store_->ListCalibrations("L", {"", 0}), magcal::Error);
  EXPECT_THROW(store_->ListCurrentParameters({}, {"", store::kMaxPageSize + 1}), magcal::Error);
  EXPECT_THROW(store_->ListCurrentParameters({}, {"c5", 10}), magcal::Error);
}

TEST_P(StoreTest, ListsCurrentParameterSetsUpdatedSinceATime) {
  Add("P1", true, 1);
  const auto p2 = Add("P2", true, 2).calibration;
  Add("P3", false, 3);  // never current
  const auto p4 = Add("P4", true, 4).calibration;
  const auto p1b = Add("P1", true, 5).calibration;  // P1 moves to the end

  std::vector<std::pair<std::string, std::int64_t>> got;
  store::PageRequest page{"", 1};
  do {
    const auto p = store_->ListCurrentParameters(p2.created_at, page);
    for (const auto& s : p.items) got.emplace_back(s.serial, s.version);
    page.page_token = p.next_page_token;
  } while (!page.page_token.empty());
  const std::vector<std::pair<std::string, std::int64_t>> want = {{"P2", 1}, {"P4", 1}, {"P1", 2}};
  EXPECT_EQ(got, want);

  const auto later =
      store_->ListCurrentParameters(p4.created_at + std::chrono::microseconds(1), {"", 10});
  ASSERT_EQ(later.items.size(), 1u);
  EXPECT_EQ(later.items[0].calibration_id, p1b.id);
  EXPECT_EQ(later.items[0].digest, p1b.parameter_digest);
  EXPECT_EQ(store_->ListCurrentParameters({}, {"", 10}).items.size(), 3u);
}

TEST_P(StoreTest, ListsEverySensorBySerialWithItsCurrentVersionAndLatestCalibration) {
  EXPECT_TRUE(store_->ListSensors({"", 10}).items.empty());
  const auto b1 = Add("B", true, 1).calibration;
  const auto a1 = Add("A", false, 2).calibration;  // rejected only: listed too
  Add("C", true, 3);
  const auto b2 = Add("B", true, 4).calibration;
  const auto b3 = Add("B", false, 5).calibration;  // newest of B, rejected
  Add("A", false, 6);
  const auto a3 = Add("A", false, 7).calibration;

  std::vector<store::SensorSummary> got;
  std::vector<std::size_t> sizes;
  store::PageRequest page{"", 2};
  for (int i = 0; i < 10; ++i) {
    const auto p = store_->ListSensors(page);
    sizes.push_back(p.items.size());
    got.insert(got.end(), p.items.begin(), p.items.end());
    page.page_token = p.next_page_token;
    if (page.page_token.empty()) break;
  }
  EXPECT_EQ(sizes, (std::vector<std::size_t>{2, 1}));
  ASSERT_EQ(got.size(), 3u);
  for (const auto& x : got) ASSERT_TRUE(x.latest) << x.serial;
  EXPECT_EQ(got[0].serial, "A");
  EXPECT_EQ(got[0].current_version, std::nullopt);
  EXPECT_EQ(got[0].current_created_at, std::nullopt);
  EXPECT_EQ(got[0].calibration_count, 3);
  EXPECT_EQ(got[0].accepted_count, 0);
  EXPECT_EQ(got[0].first_seen, a1.created_at);
  EXPECT_EQ(got[0].latest->id, a3.id);
  EXPECT_EQ(got[0].latest->status, CalibrationStatus::kRejected);
  EXPECT_EQ(got[0].latest->created_at, a3.created_at);
  EXPECT_EQ(got[1].serial, "B");
  EXPECT_EQ(got[1].current_version, 2);
  EXPECT_EQ(got[1].current_created_at, b2.created_at);
  EXPECT_EQ(got[1].calibration_count, 3);
  EXPECT_EQ(got[1].accepted_count, 2);
  EXPECT_EQ(got[1].first_seen, b1.created_at);
  EXPECT_EQ(got[1].latest->id, b3.id);
  EXPECT_EQ(got[1].latest->status, CalibrationStatus::kRejected);
  EXPECT_EQ(got[2].serial, "C");
  EXPECT_EQ(got[2].latest->status, CalibrationStatus::kAccepted);
  EXPECT_EQ(got[2].current_version, 1);

  // Each entry is what FindSensor says of that sensor.
  for (const auto& s : got) {
    const auto one = store_->FindSensor(s.serial);
    ASSERT_TRUE(one);
    EXPECT_EQ(one->calibration_count, s.calibration_count);
    EXPECT_EQ(one->current_version, s.current_version);
    ASSERT_TRUE(one->latest && s.latest);
    EXPECT_EQ(one->latest->id, s.latest->id);
  }
  // A page exactly as long as what remains has no next token; bad tokens and sizes.
  EXPECT_TRUE(store_->ListSensors({"", 3}).next_page_token.empty());
  for (const char* token : {"x", "s", "sA B", "c5", "s'"}) {
    try {
      store_->ListSensors({token, 10});
      ADD_FAILURE() << "token " << token << " was accepted";
    } catch (const magcal::Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    }
  }
  EXPECT_THROW(store_->ListSensors({"", 0}), magcal::Error);
  EXPECT_THROW(store_->ListSensors({"", store::kMaxPageSize + 1}), magcal::Error);
}

TEST_P(StoreTest, IdempotencyRecordIsWrittenWithItsCalibrationAndReplayed) {
  const store::NewIdempotency idem{"K1", "key-123", "sha256:body", 201};
  const auto first = Add("K1", true, 1, idem);
  EXPECT_FALSE(first.replayed);
  ASSERT_TRUE(first.idempotency);
  const auto stored = store_->FindIdempotency("K1", "key-123");
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->calibration_id, first.calibration.id);
  EXPECT_EQ(stored->fingerprint, "sha256:body");
  EXPECT_EQ(stored->answer_status, 201);
  EXPECT_EQ(stored->answer_body, first.calibration.document);
  EXPECT_FALSE(store_->FindIdempotency("K2", "key-123"));  // scoped

  // The repeat writes nothing and hands back the first calibration and record.
  const auto again =
      Add("K1", true, 2, store::NewIdempotency{"K1", "key-123", "sha256:other", 201});
  EXPECT_TRUE(again.replayed);
  EXPECT_EQ(again.calibration.id, first.calibration.id);
  EXPECT_EQ(again.calibration.document, first.calibration.document);
  ASSERT_TRUE(again.idempotency);
  EXPECT_EQ(again.idempotency->fingerprint, "sha256:body");
  EXPECT_EQ(store_->FindSensor("K1")->calibration_count, 1);
  EXPECT_EQ(Add("K1", true, 3).calibration.version, 2);
}

TEST_P(StoreTest, AFailingRendererLeavesNothingBehindAndNoVersionGap) {
  const auto throwing = [](const store::NewCalibration&,
                           const store::Assigned&) -> store::RenderedCalibration {
    throw std::runtime_error("render failed");
  };
  EXPECT_THROW(store_->AddCalibration(MakeCalibration("F", true, 1), throwing,
                                      store::NewIdempotency{"F", "k", "f", 201}),
               std::runtime_error);
  EXPECT_FALSE(store_->FindSensor("F"));
  EXPECT_FALSE(store_->FindIdempotency("F", "k"));
  EXPECT_EQ(Add("F", true, 2).calibration.version, 1);
}

TEST_P(StoreTest, RejectsAnInvalidSerialOrNonFiniteNumbers) {
  try {
    Add("bad serial!", true, 1);
    ADD_FAILURE();
  } catch (const magcal::Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("serial"), std::string::npos);
  }
  EXPECT_THROW(Add(std::string(65, 'a'), true, 1), magcal::Error);
  auto c = MakeCalibration("N", true, 1);
  c.parameters.model.offset(1) = std::nan("");
  try {
    store_->AddCalibration(c, Render, std::nullopt);
    ADD_FAILURE();
  } catch (const magcal::Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("offset"), std::string::npos);
  }
  EXPECT_FALSE(store_->FindSensor("N"));
}

TEST_P(StoreTest, ApiKeysAuthenticateUntilRevokedAndAreKeptOnlyAsHashes) {
  EXPECT_EQ(store_->CountActiveApiKeys(), 0);
  const auto station = store_->CreateApiKey(store::Role::kStation, "line 2");
  const auto admin = store_->CreateApiKey(store::Role::kAdmin, "ops");
  EXPECT_EQ(store_->CountActiveApiKeys(), 2);
  EXPECT_NE(station.token, admin.token);

  const auto who = store_->Authenticate(station.token);
  ASSERT_TRUE(who);
  EXPECT_EQ(who->id, station.info.id);
  EXPECT_EQ(who->role, store::Role::kStation);
  EXPECT_EQ(who->label, "line 2");
  EXPECT_EQ(store_->Authenticate(admin.token)->role, store::Role::kAdmin);

  std::string wrong = station.token;
  wrong.back() = wrong.back() == '0' ? '1' : '0';
  EXPECT_FALSE(store_->Authenticate(wrong));
  EXPECT_FALSE(store_->Authenticate(""));
  EXPECT_FALSE(store_->Authenticate(station.info.id));
  EXPECT_FALSE(store_->Authenticate(station.token + "0"));
  // Another key's secret under this key's id.
  EXPECT_FALSE(store_->Authenticate(station.info.id + admin.token.substr(16)));

  EXPECT_TRUE(store_->RevokeApiKey(station.info.id));
  EXPECT_FALSE(store_->RevokeApiKey(station.info.id));
  EXPECT_FALSE(store_->RevokeApiKey("unknown"));
  EXPECT_FALSE(store_->Authenticate(station.token));
  EXPECT_EQ(store_->CountActiveApiKeys(), 1);

  const auto keys = store_->ListApiKeys();
  ASSERT_EQ(keys.size(), 2u);
  std::set<std::string> ids;
  for (const auto& k : keys) {
    ids.insert(k.id);
    EXPECT_EQ(k.revoked_at.has_value(), k.id == station.info.id);
  }
  EXPECT_EQ(ids, (std::set<std::string>{station.info.id, admin.info.id}));
}

TEST_P(StoreTest, ImportedKeysAuthenticateAndReimportIsIdempotent) {
  // Tokens made elsewhere (another store, as `keys generate` does), e.g. kept in a Secret.
  auto elsewhere = SqliteStore::Open({":memory:", 1, 1000});
  const std::string t1 = elsewhere->CreateApiKey(store::Role::kReader, "").token;
  const std::string t2 = elsewhere->CreateApiKey(store::Role::kReader, "").token;
  const std::vector<store::ApiKeyToImport> keys = {{store::Role::kStation, "line 2", t1},
                                                   {store::Role::kAdmin, "ops", t2}};
  auto r = store_->ImportApiKeys(keys);
  EXPECT_EQ(r.added, 2);
  EXPECT_EQ(r.already_present, 0);
  const auto who = store_->Authenticate(t1);
  ASSERT_TRUE(who);
  EXPECT_EQ(who->role, store::Role::kStation);
  EXPECT_EQ(who->label, "line 2");
  EXPECT_EQ(store_->Authenticate(t2)->role, store::Role::kAdmin);

  // Every start imports the Secret again: nothing changes, a revoked key stays revoked.
  ASSERT_TRUE(store_->RevokeApiKey(t1.substr(0, 16)));
  r = store_->ImportApiKeys(keys);
  EXPECT_EQ(r.added, 0);
  EXPECT_EQ(r.already_present, 1);
  EXPECT_EQ(r.revoked, 1);
  EXPECT_EQ(r.revoked_ids, std::vector<std::string>{t1.substr(0, 16)});
  EXPECT_FALSE(store_->Authenticate(t1));
  EXPECT_EQ(store_->ListApiKeys().size(), 2u);
}

TEST_P(StoreTest, KeyImportIsAllOrNoneAndNamesTheBadKey) {
  auto elsewhere = SqliteStore::Open({":memory:", 1, 1000});
  const std::string good = elsewhere->CreateApiKey(store::Role::kReader, "").token;
  const std::string other = elsewhere->CreateApiKey(store::Role::kReader, "").token;
  const auto refused = [&](const std::vector<store::ApiKeyToImport>& keys, const std::string& why) {
    try {
      (void)store_->ImportApiKeys(keys);
      ADD_FAILURE() << "imported: " << why;
    } catch (const magcal::Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_EQ(store_->CountActiveApiKeys(), 0) << "a refused import stored something: " << why;
  };
  refused({{store::Role::kStation, "", good}, {store::Role::kStation, "", "not-a-key"}},
          "key 2 of 2: not a magcal API key");
  refused({{store::Role::kStation, "", good}, {store::Role::kAdmin, "", good}}, "listed twice");
  refused({{store::Role::kStation, std::string(201, 'x'), good}}, "200 characters");
  // The same id with another secret or another role: the Secret and the database disagree.
  ASSERT_EQ(store_->ImportApiKeys({{store::Role::kStation, "", good}}).added, 1);
  ASSERT_TRUE(store_->RevokeApiKey(good.substr(0, 16)));
  const std::string forged = good.substr(0, 17) + other.substr(17);
  refused({{store::Role::kStation, "", other}, {store::Role::kStation, "", forged}},
          "stored with another secret");
  refused({{store::Role::kAdmin, "", good}}, "stored with role station");
}

}  // namespace
}  // namespace magcal::storage::testing
