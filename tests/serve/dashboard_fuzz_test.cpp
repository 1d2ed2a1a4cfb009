// Fuzzed request bodies against the dashboard's write paths (docs/dashboard.md):
// random bytes, random JSON and mutations of valid bodies
// (byte flips, truncation, insertion, deep nesting, values of random types),
// all with the right token. Every answer must be 200, 400 or 409, the server
// must keep answering, and a body that reached the session must have been a
// well-formed one (checked here independently of the server's validation).
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_live_control.hpp"
#include "gearshift/serve/api.hpp"
#include "randomized_budget.hpp"

namespace gearshift::serve {
namespace {

using nlohmann::json;
using testing::FakeLiveControl;
using testing::kTestToken;
using testing::RecordedCall;
using testing::ServerHarness;

const std::vector<std::string>& fuzz_write_paths() {
  static const std::vector<std::string> paths{"/api/enable",    "/api/disable", "/api/reset",
                                              "/api/gearbox",   "/api/params",  "/api/operator",
                                              "/api/test/fault"};
  return paths;
}

// Valid bodies to mutate, per path index.
const std::vector<std::vector<std::string>>& seed_bodies() {
  static const std::vector<std::vector<std::string>> seeds{
      {"{}", ""},
      {"{}", ""},
      {"{}", ""},
      {R"({"gearbox": "c514"})", R"({"gearbox": "c635"})", R"({"gearbox": "x.toml"})",
       R"({"gearbox": "../x.toml"})"},
      {R"({"stability": "tdpa:amax=200"})", R"({"stability": "fixed:b=20"})",
       R"({"stability": "none"})"},
      {R"({"mode": "pointer", "target_m": [0.01, -0.02]})", R"({"mode": "release"})",
       R"({"mode": "shift", "gear": "3"})", R"({"mode": "shift", "gear": "R"})"},
      {R"({"cause": "drive_fault"})", R"({"cause": "velocity_limit"})"},
  };
  return seeds;
}

class BodyFuzzer {
 public:
  explicit BodyFuzzer(std::uint32_t seed) : rng_(seed) {}

  int uniform(int low, int high) { return std::uniform_int_distribution<int>(low, high)(rng_); }
  std::size_t index(std::size_t size) {
    return std::uniform_int_distribution<std::size_t>(0, size - 1)(rng_);
  }
  char byte() { return static_cast<char>(uniform(0, 255)); }

  std::string random_bytes(int max_length) {
    std::string out(static_cast<std::size_t>(uniform(0, max_length)), '\0');
    for (char& c : out) {
      c = byte();
    }
    return out;
  }

  // A JSON text of a random type (some not JSON at all: NaN, 1e999, bad UTF-8).
  std::string random_value(int depth = 0) {
    switch (uniform(0, depth > 2 ? 9 : 12)) {
      case 0:
        return "null";
      case 1:
        return uniform(0, 1) ? "true" : "false";
      case 2:
        return std::to_string(uniform(-1000000, 1000000));
      case 3:
        return std::to_string(std::uniform_real_distribution<double>(-1.0, 1.0)(rng_));
      case 4: {
        static const std::array<const char*, 8> odd{
            "1e999", "-1e999", "NaN", "Infinity", "1e-400", "-0", "0x10", "18446744073709551616"};
        return odd[index(odd.size())];
      }
      case 5: {
        static const std::array<const char*, 10> words{
            "\"3\"",       "\"N\"",     "\"R\"",       "\"c514\"",        "\"tdpa\"",
            "\"pointer\"", "\"shift\"", "\"release\"", "\"drive_fault\"", "\"none\""};
        return words[index(words.size())];
      }
      case 6:
        return "\"" + random_bytes(20) + "\"";  // control characters, bad UTF-8, quotes
      case 7:
        return "\"" + std::string(static_cast<std::size_t>(uniform(4000, 5000)), 'g') + "\"";
      case 8:
        return "\"\\ud800\"";  // a lone surrogate
      case 9:
        return "\"\\u0000\"";
      case 10: {
        std::string out = "[";
        const int n = uniform(0, 3);
        for (int i = 0; i < n; ++i) {
          out += (i ? "," : "") + random_value(depth + 1);
        }
        return out + "]";
      }
      case 11:
        return "{\"target_m\": " + random_value(depth + 1) + "}";
      default:
        return "[" + random_value(depth + 1) + ", " + random_value(depth + 1) + "]";
    }
  }

  std::string random_key() {
    static const std::array<const char*, 8> keys{"gearbox", "stability", "mode", "target_m",
                                                 "gear",    "cause",     "x",    ""};
    return keys[index(keys.size())];
  }

  std::string mutate(const std::string& seed) {
    std::string body = seed;
    switch (uniform(0, 8)) {
      case 0: {  // byte flips
        const int flips = uniform(1, 4);
        for (int i = 0; i < flips && !body.empty(); ++i) {
          body[index(body.size())] = byte();
        }
        return body;
      }
      case 1:  // truncation
        return body.substr(0, body.empty() ? 0 : index(body.size()));
      case 2: {  // insertion of bytes or of JSON fragments
        const std::size_t at = body.empty() ? 0 : index(body.size() + 1);
        const std::string piece = uniform(0, 1)
                                      ? random_bytes(8)
                                      : std::string(uniform(0, 1) ? "," : ":") + random_value();
        return body.insert(at, piece);
      }
      case 3: {  // deep nesting around the whole body or a value
        const auto levels = static_cast<std::size_t>(uniform(1, 3000));
        const bool objects = uniform(0, 1) == 1;
        std::string open;
        std::string close;
        for (std::size_t i = 0; i < levels; ++i) {
          open += objects ? "{\"a\":" : "[";
          close += objects ? "}" : "]";
        }
        if (uniform(0, 1)) {
          return open + body + close;
        }
        return "{\"" + random_key() + "\": " + open + "1" + close + "}";
      }
      case 4:  // a field of a random type
        return "{\"" + random_key() + "\": " + random_value() + "}";
      case 5: {  // a known shape, random values
        return "{\"mode\": " + random_value() + ", \"target_m\": " + random_value() +
               ", \"gear\": " + random_value() + "}";
      }
      case 6:  // two bodies spliced
        return body.substr(0, body.size() / 2) + seed.substr(seed.size() / 2) + body;
      case 7:  // duplicate keys: refused
        return body.empty() ? body
                            : body.substr(0, body.size() - 1) + ", \"" + random_key() +
                                  "\": " + random_value() + "}";
      default:
        return random_bytes(200);
    }
  }

 private:
  std::mt19937 rng_;
};

// ---- the independent oracle: is this a well-formed body for the path?

bool plain_string(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_string()) {
    return false;
  }
  const auto& text = it->get_ref<const std::string&>();
  if (text.empty() || text.size() > 4096) {
    return false;
  }
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x20 || b == 0x7f) {
      return false;
    }
  }
  return true;
}

// Whether some object of the (valid JSON) text has a key twice, by a SAX
// pass of its own: one set of keys per open object.
bool has_duplicate_key(const std::string& text) {
  struct Keys : json::json_sax_t {
    std::vector<std::set<std::string>> open;
    bool duplicate{false};
    bool null() override { return true; }
    bool boolean(bool /*value*/) override { return true; }
    bool number_integer(number_integer_t /*value*/) override { return true; }
    bool number_unsigned(number_unsigned_t /*value*/) override { return true; }
    bool number_float(number_float_t /*value*/, const string_t& /*text*/) override { return true; }
    bool string(string_t& /*value*/) override { return true; }
    bool binary(binary_t& /*value*/) override { return true; }
    bool start_object(std::size_t /*size*/) override {
      open.emplace_back();
      return true;
    }
    bool key(string_t& name) override {
      duplicate = duplicate || !open.back().insert(name).second;
      return true;
    }
    bool end_object() override {
      open.pop_back();
      return true;
    }
    bool start_array(std::size_t /*size*/) override { return true; }
    bool end_array() override { return true; }
    bool parse_error(std::size_t /*position*/, const std::string& /*token*/,
                     const nlohmann::detail::exception& /*error*/) override {
      return false;
    }
  } keys;
  (void)json::sax_parse(text, &keys);
  return keys.duplicate;
}

// Checks `call` against the body it came from; returns the reason it should
// never have reached the session (empty: fine).
std::string why_not_well_formed(const std::string& path, const std::string& body,
                                const RecordedCall& call, const FakeLiveControl& fake) {
  const bool bodyless = path == "/api/enable" || path == "/api/disable" || path == "/api/reset";
  if (bodyless && body.empty()) {
    return call.method == path.substr(5) ? "" : "wrong call " + call.method;
  }
  const json doc = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object()) {
    return "not a JSON object";
  }
  if (has_duplicate_key(body)) {
    return "a key appears twice in one object";
  }
  if (bodyless) {
    return call.method == path.substr(5) ? "" : "wrong call " + call.method;
  }
  if (path == "/api/gearbox") {
    if (!plain_string(doc, "gearbox")) {
      return "gearbox is not a plain string";
    }
    const std::string name = doc["gearbox"];
    const bool shipped = name == "c510" || name == "c514" || name == "c635";
    const bool file_name = name.size() > 5 && name.ends_with(".toml") &&
                           name.find_first_of("/\\") == std::string::npos &&
                           name.find("..") == std::string::npos;
    if (!shipped && !file_name) {
      return "gearbox is neither a shipped name nor a bare .toml file name";
    }
    return call.method == "set_gearbox" && call.text == doc["gearbox"] ? "" : "wrong call";
  }
  if (path == "/api/params") {
    if (!plain_string(doc, "stability")) {
      return "stability is not a plain string";
    }
    return call.method == "set_stability" && call.text == doc["stability"] ? "" : "wrong call";
  }
  if (path == "/api/test/fault") {
    if (!plain_string(doc, "cause") || doc["cause"] == "none" ||
        !control::fault_cause_from_string(doc["cause"].get<std::string>())) {
      return "cause is not a known fault cause";
    }
    return call.method == "inject_fault" &&
                   control::to_string(call.cause) == doc["cause"].get<std::string>()
               ? ""
               : "wrong call";
  }
  // /api/operator
  if (!plain_string(doc, "mode")) {
    return "mode is not a plain string";
  }
  const std::string mode = doc["mode"];
  if (mode == "release") {
    return call.method == "set_pointer" && !call.target_m ? "" : "wrong call";
  }
  if (mode == "shift") {
    if (!plain_string(doc, "gear")) {
      return "gear is not a plain string";
    }
    const std::string gear = doc["gear"];
    const bool known = gear == "N" || fake.profile().find_gear(gear) != nullptr;
    if (!known) {
      return "gear is not a gear of the profile";
    }
    return call.method == "shift_to" && call.text == gear ? "" : "wrong call";
  }
  if (mode != "pointer") {
    return "unknown mode";
  }
  const auto it = doc.find("target_m");
  if (it == doc.end() || !it->is_array() || it->size() != 2 || !(*it)[0].is_number() ||
      !(*it)[1].is_number()) {
    return "target_m is not 2 numbers";
  }
  const double x = (*it)[0].get<double>();
  const double y = (*it)[1].get<double>();
  if (!std::isfinite(x) || !std::isfinite(y)) {
    return "target_m is not finite";
  }
  if (call.method != "set_pointer" || !call.target_m) {
    return "wrong call";
  }
  const auto& sel = FakeLiveControl::kSelectionRangeM;
  const auto& eng = FakeLiveControl::kEngagementRangeM;
  if (call.target_m->x != std::clamp(x, sel[0], sel[1]) ||
      call.target_m->y != std::clamp(y, eng[0], eng[1])) {
    return "target not clamped to the workspace";
  }
  return "";
}

TEST(DashboardServerFuzz, FuzzedBodiesAreAnsweredNeverCrashAndNoMalformedOneReachesTheSession) {
  const int cases = testing_support::randomized_runs(8000, 2000);
  ServerHarness h;
  httplib::Client client = h.client();
  client.set_keep_alive(true);
  const httplib::Headers headers{{"X-Gearshift-Token", kTestToken}};
  BodyFuzzer fuzzer(20240607U);

  int reached = 0;
  int conflicts = 0;
  for (int i = 0; i < cases; ++i) {
    if (i == cases / 2) {
      // The second half also sees the session refuse (409).
      h.fake.answer_with(session::CommandResult::refused("refused by the fake"));
    }
    const std::size_t path_index = fuzzer.index(fuzz_write_paths().size());
    const std::string& path = fuzz_write_paths()[path_index];
    const std::vector<std::string>& seeds = seed_bodies()[path_index];
    const std::string body = fuzzer.mutate(seeds[fuzzer.index(seeds.size())]);
    ASSERT_LT(body.size(), kMaxBodyBytes);

    const std::size_t before = h.fake.call_count();
    const httplib::Result res = client.Post(path, headers, body, "application/json");
    ASSERT_TRUE(res) << "case " << i << ": no answer (" << httplib::to_string(res.error())
                     << ") to " << path << " "
                     << json(body).dump(-1, ' ', true, json::error_handler_t::replace);
    const int status = res->status;
    conflicts += status == 409 ? 1 : 0;
    ASSERT_TRUE(status == 200 || status == 400 || status == 409)
        << "case " << i << ": " << status << " " << res->body;
    const std::size_t after = h.fake.call_count();
    ASSERT_LE(after - before, 1U);
    if (after > before) {
      ++reached;
      const std::string why = why_not_well_formed(path, body, h.fake.calls().back(), h.fake);
      ASSERT_TRUE(why.empty()) << "case " << i << ": " << path << " "
                               << json(body).dump(-1, ' ', true, json::error_handler_t::replace)
                               << " reached the session: " << why;
      ASSERT_NE(status, 400) << "case " << i << ": a body that reached the session is valid";
    } else {
      ASSERT_EQ(status, 400) << "case " << i << ": answered " << status << " without a call";
    }
  }
  RecordProperty("cases", cases);
  RecordProperty("reached_the_session", reached);
  RecordProperty("conflicts", conflicts);
  // The mix exercised both sides (else the fuzzer says nothing).
  EXPECT_GT(reached, cases / 50) << "too few valid bodies";
  EXPECT_LT(reached, cases / 2) << "too few malformed bodies";
  EXPECT_GT(conflicts, 0);

  const httplib::Result state = h.get("/api/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200);
}

TEST(DashboardServerFuzz, FuzzedTraceQueriesAreAnsweredWith200Or400) {
  const int cases = testing_support::randomized_runs(500, 100);
  ServerHarness h;
  httplib::Client client = h.client();
  client.set_keep_alive(true);
  BodyFuzzer fuzzer(7U);
  for (int i = 0; i < cases; ++i) {
    httplib::Params params;
    params.emplace(fuzzer.uniform(0, 1) ? "since" : "max", fuzzer.random_bytes(24));
    if (fuzzer.uniform(0, 1)) {
      params.emplace("max", std::to_string(fuzzer.uniform(-5, 20000)));
    }
    const httplib::Result res = client.Get("/api/trace", params, httplib::Headers{});
    ASSERT_TRUE(res) << "case " << i;
    ASSERT_TRUE(res->status == 200 || res->status == 400) << "case " << i << ": " << res->status;
  }
  const httplib::Result state = h.get("/api/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200);
}

}  // namespace
}  // namespace gearshift::serve
