// Signed parameter sets (docs/spec/api.md §6.4) end to end: the real magcal-server with a key
// file made by `magcal-server keygen`, the real `magcal` tool and the client library. Every
// way a set reaches a production station — served, cached, exported to a file, synced in
// bulk — is refused when one byte changed, when an unlisted key signed it, or when it carries
// another set's signature; a rotation keeps the sets signed before it verifiable. A thermal
// set's signature covers its temperature block.

#include "magcal/wire/signature.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <thread>

#include "magcal/client/client.h"
#include "magcal/common/ed25519.h"
#include "magcal/testing/magcal_cli.h"
#include "magcal/testing/server_process.h"
#include "magcal/wire/resources.h"

namespace magcal::testing {
namespace {

constexpr int kUntrusted = 8;  // magcal's exit code for a refused set (errors.h)

/// One byte of `text` changed: the first `needle`'s character after it.
std::string Flip(std::string text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  if (at == std::string::npos) return text;
  char& c = text[at + needle.size()];
  c = c == '0' ? '1' : '0';
  return text;
}

/// Replaces the value of the "signature" member of an exported file.
std::string WithSignature(const std::string& file, const std::string& signature) {
  nlohmann::json doc = nlohmann::json::parse(file);
  doc["signature"] = signature;
  return doc.dump() + "\n";
}

/// Runs `call` and expects the library to refuse with FailureKind::kUntrusted.
template <typename F>
void ExpectUntrusted(F call, const std::string& what) {
  try {
    (void)call();
    ADD_FAILURE() << what << " was accepted by the library";
  } catch (const client::ClientError& e) {
    EXPECT_EQ(e.kind(), client::FailureKind::kUntrusted) << e.what();
  }
}

/// A loopback server that answers the parameter routes with fixed bytes (a tampering relay).
class FixedServer {
 public:
  FixedServer(std::string single, std::string single_signature, std::string page) {
    server_.Get(R"(/v1/sensors/([^/]+)/parameters)",
                [single, single_signature](const httplib::Request&, httplib::Response& res) {
                  if (!single_signature.empty()) {
                    res.set_header(wire::kSignatureHeader, single_signature);
                  }
                  res.set_content(single, "application/json");
                });
    server_.Get("/v1/parameters", [page](const httplib::Request&, httplib::Response& res) {
      res.set_content(page, "application/json");
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    for (int i = 0; i < 500 && !server_.is_running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~FixedServer() {
    server_.stop();
    thread_.join();
  }
  [[nodiscard]] std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
};

class Signatures : public ::testing::Test {
 protected:
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;

  std::filesystem::path KeyFile() const { return dir_.path() / "server" / "signing-keys.json"; }
  void Keygen(const std::string& id, const std::filesystem::path& file) {
    const RunResult r = RunServerCommand({"keygen", "--signing-key-file", file, "--id", id});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out.rfind(id + " ed25519 ", 0), 0u) << r.out;
  }
  void StartServer() {
    ServerProcess::Options options;
    options.directory = dir_ / "server";
    options.extra_args = {"--signing-key-file", KeyFile()};
    server_ = std::make_unique<ServerProcess>(options);
  }
  void SetUp() override {
    std::filesystem::create_directories(dir_ / "server");
    Keygen("k1", KeyFile());
    StartServer();
    RunResult r = Magcal({"simulate", "--samples-per-turn", "12", "--turns", "1", "--seed", "7",
                          "-o", dir_ / "run.json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* serial : {"SN-SIG-A", "SN-SIG-B"}) {
      r = Magcal({"submit", serial, dir_ / "run.json"}, Env(""));
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    WriteTrustFile(dir_ / "trust.json");
  }
  void WriteTrustFile(const std::filesystem::path& path) {
    const auto res = server_->Client()->Get("/v1/signing-keys");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200);
    WriteFile(path, res->body);
  }
  std::map<std::string, std::string> Env(const std::string& trust = "trust.json") const {
    std::map<std::string, std::string> env = {{"MAGCAL_SERVER", server_->url()},
                                              {"MAGCAL_CACHE_DIR", dir_ / "cache"}};
    if (!trust.empty()) env["MAGCAL_TRUST_FILE"] = dir_ / trust;
    return env;
  }
  /// `magcal apply` of a file to one row: the set is verified before anything is applied.
  RunResult Apply(const std::string& file, std::map<std::string, std::string> env) {
    WriteFile(dir_ / "row.csv", "vx,vy,vz\n2.5,2.5,2.5\n");
    return Magcal({"apply", "--params", dir_ / file, "-i", dir_ / "row.csv"}, std::move(env));
  }
};

TEST_F(Signatures, EveryPathRefusesAChangedByteAnUnlistedKeyAndAnotherSetsSignature) {
  // Served: the header verifies over the exact body, with the key the server lists.
  const auto res = server_->Client()->Get("/v1/sensors/SN-SIG-A/parameters");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const std::string header = res->get_header_value(wire::kSignatureHeader);
  const std::optional<wire::Signature> sig = wire::ParseSignature(header);
  ASSERT_TRUE(sig) << header;
  EXPECT_EQ(sig->key_id, "k1");
  const wire::SigningKeyList keys = wire::ParseSigningKeyList(ReadFile(dir_ / "trust.json"));
  ASSERT_EQ(keys.keys.size(), 1u);
  EXPECT_EQ(wire::CheckSignature(res->body, sig, keys), wire::SignatureCheck::kValid);
  EXPECT_EQ(wire::CheckSignature(Flip(res->body, "\"version\":"), sig, keys),
            wire::SignatureCheck::kInvalid);

  // The CLI exports both sets with their signatures; they apply.
  RunResult r = Magcal({"params", "SN-SIG-A", "-o", dir_ / "a.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("signature by key k1"), std::string::npos) << r.err;
  r = Magcal({"params", "SN-SIG-B", "-o", dir_ / "b.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Apply("a.json", Env());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string a = ReadFile(dir_ / "a.json");
  const std::string b = ReadFile(dir_ / "b.json");

  // A file: one flipped byte in a member the digest does not cover, in the signature, a
  // signature of the other serial's set: each refused, with exit 8 and one sentence.
  WriteFile(dir_ / "flip.json", Flip(a, "\"created_at\":\"20"));
  r = Apply("flip.json", Env());
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "fails its signature by key k1");
  WriteFile(dir_ / "flip-sig.json", Flip(a, "ed25519="));
  r = Apply("flip-sig.json", Env());
  EXPECT_EQ(r.exit_code, kUntrusted) << r.err;
  const std::string b_signature = nlohmann::json::parse(b)["signature"].get<std::string>();
  WriteFile(dir_ / "swapped.json", WithSignature(a, b_signature));
  r = Apply("swapped.json", Env());
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "fails its signature");
  // Unsigned: accepted by default, refused when the station requires signatures.
  nlohmann::json unsigned_doc = nlohmann::json::parse(a);
  unsigned_doc.erase("signature");
  WriteFile(dir_ / "unsigned.json", unsigned_doc.dump());
  r = Apply("unsigned.json", Env());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  auto required = Env();
  required["MAGCAL_REQUIRE_SIGNATURE"] = "1";
  r = Apply("unsigned.json", required);
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "is not signed and this station requires signatures");
  auto no_trust = Env("");
  no_trust["MAGCAL_REQUIRE_SIGNATURE"] = "1";
  r = Apply("a.json", no_trust);
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "no trust file is given");

  // An unlisted key: a trust file that lists only another key refuses every path.
  Keygen("other", dir_ / "other-keys.json");
  {
    const RunResult t =
        RunServerCommand({"trust-file", "--signing-key-file", dir_ / "other-keys.json"});
    ASSERT_EQ(t.exit_code, 0) << t.err;
    EXPECT_EQ(t.out.find("private"), std::string::npos) << t.out;
    WriteFile(dir_ / "other-trust.json", t.out);
  }
  r = Apply("a.json", Env("other-trust.json"));
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "is signed by key k1, which the trust file");
  r = Magcal({"params", "SN-SIG-A", "--no-cache"}, Env("other-trust.json"));
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "which the trust file");
  EXPECT_TRUE(r.out.empty()) << r.out;
  r = Magcal({"sync", "--since", "2020-01-01", dir_ / "sync-other"}, Env("other-trust.json"));
  EXPECT_EQ(r.exit_code, kUntrusted);
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "sync-other" / "SN-SIG-A.json"));
  client::ClientOptions options;
  options.server_url = server_->url();
  options.trust_file = dir_ / "other-trust.json";
  ExpectUntrusted([&] { return client::Client(options).Parameters("SN-SIG-A"); },
                  "a set signed by an unlisted key");

  // Bulk: the synced files verify offline with apply.
  r = Magcal({"sync", "--since", "2020-01-01", dir_ / "sync"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("every signature checked"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(dir_.path() / "sync" / "SN-SIG-A.json"), a);
  r = Apply("sync/SN-SIG-B.json", Env());
  EXPECT_EQ(r.exit_code, 0) << r.err;

  // Served, through a relay that changes one byte: params, sync and the library refuse.
  {
    const std::string page = R"({"items":[)" + Flip(b, "\"created_at\":\"20") + "]}";
    FixedServer relay(Flip(res->body, "\"created_at\":\"20"), header, page);
    auto env = Env();
    env["MAGCAL_SERVER"] = relay.url();
    r = Magcal({"params", "SN-SIG-A", "--no-cache"}, env);
    EXPECT_EQ(r.exit_code, kUntrusted);
    ExpectOneErrorLine(r, "the server's parameter set of SN-SIG-A fails its signature");
    r = Magcal({"sync", "--since", "2020-01-01", dir_ / "sync-relay"}, env);
    EXPECT_EQ(r.exit_code, kUntrusted);
    ExpectOneErrorLine(r, "fails its signature");
    EXPECT_FALSE(std::filesystem::exists(dir_.path() / "sync-relay" / "SN-SIG-B.json"));
    options.server_url = relay.url();
    options.trust_file = dir_ / "trust.json";
    ExpectUntrusted([&] { return client::Client(options).ParametersSince("2020-01-01"); },
                    "a changed bulk item");
    ExpectUntrusted([&] { return client::Client(options).Parameters("SN-SIG-A"); },
                    "a changed served set");
  }
  // Served intact, but with the other serial's genuine signature: refused the same way.
  {
    nlohmann::json item = nlohmann::json::parse(a);
    item["signature"] = b_signature;
    FixedServer relay(res->body, b_signature, R"({"items":[)" + item.dump() + "]}");
    auto env = Env();
    env["MAGCAL_SERVER"] = relay.url();
    r = Magcal({"params", "SN-SIG-A", "--no-cache"}, env);
    EXPECT_EQ(r.exit_code, kUntrusted);
    ExpectOneErrorLine(r, "fails its signature");
    r = Magcal({"sync", "--since", "2020-01-01", dir_ / "sync-swapped"}, env);
    EXPECT_EQ(r.exit_code, kUntrusted);
    EXPECT_FALSE(std::filesystem::exists(dir_.path() / "sync-swapped" / "SN-SIG-A.json"));
    options.server_url = relay.url();
    ExpectUntrusted([&] { return client::Client(options).Parameters("SN-SIG-A"); },
                    "a set with another set's signature");
    ExpectUntrusted([&] { return client::Client(options).ParametersSince("2020-01-01"); },
                    "a bulk item with another set's signature");
  }

  // Cached: one flipped byte in the cached answer; offline, params refuses it.
  r = Magcal({"params", "SN-SIG-A"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::filesystem::path entry;
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir_ / "cache")) {
    if (f.path().filename() == "current.json" && f.path().parent_path().filename() == "SN-SIG-A") {
      entry = f.path();
    }
  }
  ASSERT_FALSE(entry.empty());
  WriteFile(entry, Flip(ReadFile(entry), "created_at\\\":\\\"20"));
  server_->Terminate();
  r = Magcal({"params", "SN-SIG-A", "--attempts", "1"}, Env());
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "the cached parameter set of SN-SIG-A in");
  EXPECT_TRUE(r.out.empty()) << r.out;
  options.server_url = server_->url();
  options.cache_dir = dir_ / "cache";
  options.max_attempts = 1;
  ExpectUntrusted([&] { return client::Client(options).Parameters("SN-SIG-A"); },
                  "a changed cache entry");
}

TEST_F(Signatures, ARotationKeepsOldSetsVerifiableAndThePrivateKeyIsNeverShown) {
  RunResult r = Magcal({"params", "SN-SIG-A", "-o", dir_ / "old.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::stat(KeyFile().c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string private_b64 =
      nlohmann::json::parse(ReadFile(KeyFile()))["keys"][0]["private_key"].get<std::string>();
  ASSERT_EQ(Base64Decode(private_b64).value_or("").size(), ed25519::kPrivateKeyBytes);

  server_->Terminate();
  const std::string first_log = server_->Log();
  Keygen("k2", KeyFile());
  StartServer();
  WriteTrustFile(dir_ / "trust2.json");
  const wire::SigningKeyList keys = wire::ParseSigningKeyList(ReadFile(dir_ / "trust2.json"));
  ASSERT_EQ(keys.keys.size(), 2u);
  ASSERT_NE(keys.Find("k1"), nullptr);
  EXPECT_EQ(keys.Find("k1")->status, "retired");
  ASSERT_NE(keys.Find("k2"), nullptr);
  EXPECT_EQ(keys.Find("k2")->status, "active");
  // The retired key's private half left the file.
  const std::string key_file = ReadFile(KeyFile());
  EXPECT_EQ(key_file.find(private_b64), std::string::npos);

  r = Apply("old.json", Env("trust2.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = Magcal({"params", "SN-SIG-A", "--no-cache", "-o", dir_ / "new.json"}, Env("trust2.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("signature by key k2"), std::string::npos) << r.err;
  // The old trust file lists only k1: the new set is refused until the stations get the new one.
  r = Apply("new.json", Env("trust.json"));
  EXPECT_EQ(r.exit_code, kUntrusted);
  ExpectOneErrorLine(r, "is signed by key k2");

  // Neither the log nor any answer shows a private key.
  const std::string active_b64 = nlohmann::json::parse(key_file)["keys"][1]["private_key"];
  for (const std::string& text : {first_log, server_->Log(), ReadFile(dir_ / "trust2.json")}) {
    EXPECT_EQ(text.find(private_b64), std::string::npos);
    EXPECT_EQ(text.find(active_b64), std::string::npos);
  }
  EXPECT_NE(server_->Log().find("\"signing_key\":\"k2\""), std::string::npos) << server_->Log();
}

TEST(SignatureFormat, Rfc8032VectorAndStrictParsing) {
  // RFC 8032 §7.1, TEST 1 (the empty message).
  auto hex = [](const std::string& h) {
    std::string out;
    for (std::size_t i = 0; i < h.size(); i += 2) {
      out.push_back(static_cast<char>(std::stoi(h.substr(i, 2), nullptr, 16)));
    }
    return out;
  };
  const std::string secret =
      hex("9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60");
  const std::string pub = hex("d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a");
  const std::string sig = hex(
      "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bacc61e39701cf9"
      "b46bd25bf5f0595bbe24655141438e7a100b");
  EXPECT_EQ(ed25519::PublicKeyOf(secret), pub);
  EXPECT_EQ(ed25519::Sign(secret, ""), sig);
  EXPECT_TRUE(ed25519::Verify(pub, "", sig));
  EXPECT_FALSE(ed25519::Verify(pub, "x", sig));
  EXPECT_FALSE(ed25519::Verify(pub.substr(1), "", sig));

  const std::string value = wire::FormatSignature({"k1", sig});
  EXPECT_EQ(wire::ParseSignature(value), (wire::Signature{"k1", sig}));
  const std::string b64 = Base64Encode(sig);
  EXPECT_TRUE(wire::ParseSignature("ed25519=" + b64 + ",keyid=k1"));
  std::string why;
  for (const std::string& bad :
       {std::string("keyid=k1"), "keyid=k1, ed25519=" + b64.substr(4), "keyid=k 1, ed25519=" + b64,
        "keyid=k1, ed25519=" + b64 + ", keyid=k2", "keyid=k1, rsa=" + b64, std::string(600, 'a')}) {
    EXPECT_FALSE(wire::ParseSignature(bad, &why)) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
  EXPECT_EQ(Base64Decode("YQ=="), "a");
  EXPECT_EQ(Base64Decode("YWI="), "ab");
  for (const char* bad : {"YQ=", "Y===", "YQ==YQ==", "Y Q==", "=YQ=", ""}) {
    EXPECT_FALSE(Base64Decode(bad)) << bad;
  }
}

TEST_F(Signatures, AThermalSetIsSignedWithItsTemperatureBlockAndAppliedAtItsTemperature) {
  nlohmann::json ids = nlohmann::json::array();
  for (const double t : {-10.0, 20.0, 50.0}) {
    const std::filesystem::path file = dir_ / ("plateau" + std::to_string(ids.size()) + ".json");
    const RunResult sim = Magcal({"simulate", "--samples-per-turn", "36", "--turns", "1", "--seed",
                                  std::to_string(40 + ids.size()), "--method", "robust",
                                  "--chamber-C", std::to_string(t), "--gain-tempco-ppm", "-800",
                                  "--offset-tempco-nT", "20", "-o", file});
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const auto res = server_->Client()->Post("/v1/sensors/SN-SIG-T/calibrations", ReadFile(file),
                                             "application/json");
    ASSERT_TRUE(res && res->status == 201) << (res ? res->body : "no answer");
    ids.push_back(nlohmann::json::parse(res->body)["id"]);
  }
  const auto fit = server_->Client()->Post(
      "/v1/sensors/SN-SIG-T/thermal-models",
      nlohmann::json{{"calibrations", ids}, {"t0_C", 20}}.dump(), "application/json");
  ASSERT_TRUE(fit);
  ASSERT_EQ(fit->status, 201) << fit->body;
  RunResult r = Magcal({"params", "SN-SIG-T", "-o", dir_ / "t.json"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("signature by key k1"), std::string::npos) << r.err;
  const std::string file = ReadFile(dir_ / "t.json");
  EXPECT_NE(file.find("\"temperature\""), std::string::npos) << file;
  // Applied at each row's temperature once verified.
  WriteFile(dir_ / "rows.csv", "vx,vy,vz,temperature_C\n2.5,2.5,2.5,35\n2.5,2.5,2.5,0\n");
  r = Magcal({"apply", "--params", dir_ / "t.json", "-i", dir_ / "rows.csv", "--temperature-column",
              "temperature_C"},
             Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 3) << r.out;
  // A C header carries the block; a CSV row cannot, so it is refused.
  r = Magcal({"params", "SN-SIG-T", "--format", "c-header"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("#define MAGCAL_THERMAL 1\n#define MAGCAL_T0_C 20\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("static const double MAGCAL_THERMAL_COEFFICIENTS[12]["), std::string::npos)
      << r.out;
  r = Magcal({"params", "SN-SIG-A", "--format", "c-header"}, Env());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("MAGCAL_THERMAL"), std::string::npos) << r.out;
  r = Magcal({"--quiet", "params", "SN-SIG-T", "--format", "csv"}, Env());
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneErrorLine(r, "is a thermal parameter set: a CSV row carries M and c only");
  // A changed coefficient with a digest made to match: the signature still refuses it.
  nlohmann::json doc = nlohmann::json::parse(file);
  const std::string signature = doc["signature"].get<std::string>();
  doc.erase("signature");
  wire::ParameterSet set = wire::ParameterSetFromJson(doc);
  ASSERT_TRUE(set.temperature);
  set.temperature->coefficients[9][0] += 1e-3;
  set.digest = wire::ParameterDigest(set);
  nlohmann::json tampered = wire::ToJson(set);
  tampered["signature"] = signature;
  WriteFile(dir_ / "tampered.json", tampered.dump());
  r = Apply("tampered.json", Env());
  EXPECT_EQ(r.exit_code, kUntrusted) << r.err;
  ExpectOneErrorLine(r, "fails its signature");
}

}  // namespace
}  // namespace magcal::testing
